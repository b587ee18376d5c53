"""vdbp_farm: render-farm submission for vdb_photon (Slurm job arrays, OpenCue job specs).

Python 3 standard library only. The command is pipeline/vdbp-farm; docs/farm-slurm.md.
"""
