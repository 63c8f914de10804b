"""Numerics on the model, never on the case: modes, reduction, statics, harmonic and steady response,
equations of motion and their integration, verdicts."""
