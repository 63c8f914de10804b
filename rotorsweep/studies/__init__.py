"""Many runs of one case: the study toolkit, parameter sweeps, stability boundaries, their executors."""
