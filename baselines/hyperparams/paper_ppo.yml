# RL Zoo hyperparameters of DRL+PPO exactly as the paper ran it, for every ModBot robot:
# the DRL policy with its two learning rates (actor 1e-2, critic 5e-4, both decaying
# linearly), which RL Zoo's own PPO cannot express.
#   python -m baselines.rl_zoo --algo paper_ppo --env ModBot-Spider-v0
# 10 environments x 150 steps per update, 100 updates: 1000 episodes of 30 s.
paper: &paper
  n_envs: 10
  n_timesteps: 150000
  policy: 'DrlPolicy'
  n_steps: 150
  batch_size: 750
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_1e-2
  policy_kwargs: "dict(actor_lr_scale=1.0, critic_lr_scale=0.05)"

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
