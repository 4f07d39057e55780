# Sourced after setup.sh where a command runs MJX-Warp: warp-lang from the three chunks that
# ../shared/tools/device-warp.sh made and three runs before this one left in /tmp/wstore.
cat /tmp/wstore/wl.* > /tmp/warp_lang-1.20.0-py3-none-manylinux_2_28_x86_64.whl || { echo "no warp chunks in /tmp/wstore"; exit 1; }
python3 -m pip install -q --no-index --no-deps --no-compile --no-cache-dir --target /tmp/site /tmp/warp_lang-*.whl >/dev/null 2>&1 || { echo "warp install failed"; exit 1; }
python3 -c "import warp; print('warp', warp.__version__)" || exit 1
