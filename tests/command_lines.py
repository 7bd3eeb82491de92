"""The command lines that the command-line tests share (``test_command_lines.py``,
``test_links.py``): each command's module, and the smallest run a command makes."""

#: The arguments of the smallest training: one evaluation of one step, fast physics.
TINY = ["--physics", "fast", "--max-episode-steps", "1", "--evaluations", "1"]

#: Each command, by the name the tests give it, and the module whose ``main(argv)`` it is.
COMMANDS = {
    "train": "baselines.train",
    "enjoy": "baselines.enjoy",
    "plot": "baselines.plot",
    "study": "baselines.study.__main__",
    "generate": "zoo.generate",
    "draw": "zoo.draw",
    "descriptors": "zoo.descriptors",
    "cost_table": "benchmarks.cost_table",
    "convergence": "benchmarks.convergence",
    "env_overhead": "benchmarks.env_overhead",
    "population": "benchmarks.population",
}
