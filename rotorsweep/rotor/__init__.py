"""The machine as its case describes it: the case, the mesh, the finite elements, the model, drives and loads."""
