policy: highly_structured
early_stop: true
seeds: 1
seed: 0
total_steps: 100000
num_envs: 10
updates_per_step: 1.0
random_steps: 10000
buffer_size: 300000
buffer_dtype: float32
eval_every: 10000
eval_episodes: 10
overlap_evaluation: true
agent:
  lr: 0.001
  batch_size: 100
  exploration_noise: 0.1
  discount: 0.99
  tau: 0.005
  policy_noise: 0.2
  noise_clip: 0.5
  policy_delay: 2
  actor_hidden:
  - 400
  - 300
  critic_hidden:
  - 400
  - 300
  ddpg_updates: 100
task:
  episode_steps: 1000
  max_pitch: 1.0
  min_height: 0.3
  v_min: 1.0
  v_max: 5.0
  energy_weight: 0.0
  impedance_every_substep: true
  contact_threshold: 0.001
  fault_velocity: 10000.0
physics:
  xml_path: ''
  physics_dt: 0.005
  substeps: 2
  solver_iterations: 4
  ls_iterations: 8
  implicit_damping: false
out_dir: /tmp/cpumain/run_5626
overwrite: false
resume: ''
progress: false
