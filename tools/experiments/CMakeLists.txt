# Experiment drivers (C++), one folder each; driven by tests/experiments/experiment_*.py.
rc_add_subfolders()
