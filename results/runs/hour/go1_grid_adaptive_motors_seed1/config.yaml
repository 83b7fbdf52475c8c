env:
  robot: go1
  robot_xml: null
  num_envs: 1024
  sim_dt: 0.005
  decimation: 4
  episode_length_s: 20.0
  command_resample_s: null
  stagger_episodes: true
  action_clip: 10.0
  push_interval_s: 15.0
  push_velocity: 1.0
  max_tilt: 1.0
  contact_force_threshold: 1.0
  thighs_end_episodes: true
  joint_damping: 0.0
  only_positive_rewards: false
  heading_gain: 1.0
  heading_correction_limit: 1.0
  history_length: 15
  seed: 0
  backend: cpu
  warp_device: null
  solver:
    cone: pyramidal
    iterations: 100
    ls_iterations: 50
    joint_frictionloss: true
    integrator: implicitfast
    nthread: 2
  terrain:
    kinds:
    - flat
    tile_friction: 0.35
    rough_amplitude: 0.04
    stone_height: 0.06
    stone_size: 0.2
    stone_density: 0.35
    size: 10.0
    resolution: 0.05
    seed: 0
  randomization:
    enabled: true
    friction:
    - 0.5
    - 1.25
    restitution:
    - 0.0
    - 0.5
    added_mass:
    - -1.0
    - 3.0
    mass_relative: true
    com_offset: 0.05
    motor_strength:
    - 0.9
    - 1.1
    kp_factor:
    - 0.9
    - 1.1
    kd_factor:
    - 0.9
    - 1.1
    max_latency_steps: 1
    min_latency_steps: 0
    joint_friction:
    - 0.9
    - 1.1
    joint_armature:
    - 1.0
    - 1.05
  noise:
    level: 1.0
    gravity: 0.05
    dof_pos: 0.01
    dof_vel: 1.5
    ang_vel: 0.2
  rewards:
    tracking_lin_vel: 1.0
    tracking_ang_vel: 0.5
    lin_vel_z: -2.0
    ang_vel_xy: -0.05
    orientation: -5.0
    torques: -0.0001
    dof_acc: -2.5e-07
    action_rate: -0.01
    collision: -1.0
    dof_pos_limits: -10.0
    feet_air_time: 1.0
    tracking_progress: 1.0
    tracking_sigma: 0.25
    air_time_target: 0.5
    soft_dof_pos_limit: 0.9
  motor:
    envelope: dc
    stall_torque: null
    no_load_speed: null
curriculum:
  name: grid_adaptive
  r_lin_threshold: 0.8
  r_ang_threshold: 0.5
  bump: 0.2
  local_range:
  - 0.75
  - 0.0
  - 0.55
  initial_cells: overlap
  commands_in: box
grid:
  limits:
  - 7.0
  - 1.0
  - 2.0
  bins:
  - 20
  - 10
  - 10
  initial:
  - 1.0
  - 0.5
  - 1.0
  step:
  - 0.5
  - 0.5
  - 0.5
  reverse_vx_limit: 1.0
ppo:
  num_steps_per_env: 24
  num_learning_epochs: 5
  num_mini_batches: 4
  learning_rate: 0.001
  schedule: adaptive
  desired_kl: 0.01
  gamma: 0.99
  lam: 0.95
  clip_param: 0.2
  entropy_coef: 0.01
  value_loss_coef: 1.0
  max_grad_norm: 1.0
policy:
  hidden_dims:
  - 256
  - 128
  - 64
  activation: elu
  init_std: 1.0
  obs_normalization: true
  encoder_hidden_dims:
  - 64
  - 32
  latent_dim: 8
student:
  hidden_dims:
  - 128
  - 64
  learning_rate: 0.001
  num_learning_epochs: 1
  num_mini_batches: 4
  dagger_interval: 5
  dagger_start: 300
damping_warmup_iterations: 400
iterations: 900
max_minutes: null
save_interval: 50
seed: 1
device: cpu
update_precision: fp32
preset: cpu
log_dir: .
logger: tensorboard
wandb_project: hacl
run_name: go1_grid_adaptive_motors_seed1
