# RL Zoo hyperparameters of PPO for every ModBot robot, the paper's settings as far as
# RL Zoo's own PPO expresses them:
#   python -m rl_zoo3.train --algo ppo --env ModBot-Spider-v0 --gym-packages modbot_gym \
#       -conf baselines/hyperparams/ppo.yml
# 10 environments x 150 steps per update, 100 updates (1000 episodes of 30 s), 4 epochs
# of minibatches of 750, the paper's discount, GAE, clip, entropy, value and gradient
# settings. Not expressible here: the paper's DRL policy (two tanh encoders per
# network) and its two learning rates (actor 1e-2, critic 5e-4), so this uses SB3's MLP
# with tanh and the critic's rate for both networks; --algo paper_ppo through
# python -m baselines.rl_zoo runs the paper's exact PPO.
paper: &paper
  n_envs: 10
  n_timesteps: 150000
  policy: 'MlpPolicy'
  n_steps: 150
  batch_size: 750
  n_epochs: 4
  gamma: 0.99
  gae_lambda: 0.95
  clip_range: 0.2
  ent_coef: 0.01
  vf_coef: 0.5
  max_grad_norm: 0.5
  learning_rate: lin_5e-4
  policy_kwargs: "dict(net_arch=dict(pi=[32, 32], vf=[32, 32]), activation_fn=nn.Tanh)"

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
