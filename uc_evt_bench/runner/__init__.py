"""The shared runner: protocols, episode execution, metrics, the results file, executors and agent loading."""
