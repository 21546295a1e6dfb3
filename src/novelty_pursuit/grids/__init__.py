"""Many runs: local and Ray grids, the reproduce targets and their tables, Table 2, sweeps."""
