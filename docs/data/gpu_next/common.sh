# sourced by each command: budget clock, env, filter for the GPU image's noise
set -u
START=$SECONDS
left() { echo $(( BUDGET - (SECONDS - START) )); }
export JAX_DEFAULT_MATMUL_PRECISION=highest PYTHONUNBUFFERED=1
F="import warp\|import mujoco_warp\|WARNING: Target"
nvidia-smi --query-gpu=name,driver_version,memory.total --format=csv,noheader
# every package the project imports, so that a missing one ends the call at once, not after it
python3 -c "import jax, mujoco.mjx, brax, hydra, tensorboardX, tqdm; print('jax', jax.__version__, jax.devices())" 2>&1 | grep -v "$F"
[ "${PIPESTATUS[0]}" -eq 0 ] || { echo "a package is missing on the device machine: rebuild .whl with docs/data/gpu_next/wheels.sh"; exit 4; }
