# RL Zoo hyperparameters of CPG+CMA-ES for every ModBot robot.
#   python -m baselines.rl_zoo --algo cmaes --env ModBot-Spider-v0
# n_timesteps: 1000 evaluations of 150 control steps; pycma's default population
# (4 + 3 ln dim) and step size the initial distribution's standard deviation.
paper: &paper
  n_timesteps: 150000
  policy: 'CpgPolicy'

ModBot-Babya-v0: *paper
ModBot-Babyb-v0: *paper
ModBot-Blokky-v0: *paper
ModBot-Garrix-v0: *paper
ModBot-Gecko-v0: *paper
ModBot-Insect-v0: *paper
ModBot-Linkin-v0: *paper
ModBot-Longleg-v0: *paper
ModBot-Penguin-v0: *paper
ModBot-Pentapod-v0: *paper
ModBot-Queen-v0: *paper
ModBot-Salamander-v0: *paper
ModBot-Snake-v0: *paper
ModBot-Spider-v0: *paper
ModBot-Squarish-v0: *paper
ModBot-Stingray-v0: *paper
ModBot-Tinlicker-v0: *paper
ModBot-Turtle-v0: *paper
ModBot-Ww-v0: *paper
ModBot-Zappa-v0: *paper
