# sourced by each command: budget clock, env, filter for the GPU image's noise
set -u
START=$SECONDS
left() { echo $(( BUDGET - (SECONDS - START) )); }
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1
F="import warp\|import mujoco_warp\|WARNING: Target"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
python3 -c "import jax; print('jax', jax.__version__, jax.devices())"
