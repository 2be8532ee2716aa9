# Host side of the compute kernels, each with a CPU reference (pose scoring, ICP: issue 5). Empty so far.
