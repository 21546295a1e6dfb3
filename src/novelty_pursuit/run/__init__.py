"""One run from config to folder: the driver and its loop, collection, measurement, evaluation, checkpoints and the run folder; each kind of run's state."""
