"""Developer tools: the SegFormer export, the generated interface doc and SROS2 policy, the benchmarks'
timing helper."""
