# Source me:  source tools/env.sh
# Gives a shell where the workspace packages import and `ros2 run manipulator_sim plant` works.
_ws_root="$(cd "$(dirname "${BASH_SOURCE[0]:-$0}")/.." && pwd)"
if [ ! -x "$_ws_root/.venv/bin/python" ] || [ ! -f "$_ws_root/ros2_ws/install/local_setup.sh" ]; then
  echo "tools/env.sh: run 'make setup' first" >&2
  return 1 2>/dev/null || exit 1
fi
# shellcheck disable=SC1091
source "$_ws_root/.venv/bin/activate"
# The colcon install prefixes (this replaces AMENT_PREFIX_PATH with the workspace's prefixes) ...
# shellcheck disable=SC1091
COLCON_CURRENT_PREFIX="$_ws_root/ros2_ws/install" source "$_ws_root/ros2_ws/install/local_setup.sh"
# ... so put back the ament prefix that the ROS wheels installed into the venv itself.
export AMENT_PREFIX_PATH="${AMENT_PREFIX_PATH:+$AMENT_PREFIX_PATH:}$_ws_root/.venv"
# Keep DDS on this machine.
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export RMW_IMPLEMENTATION="${RMW_IMPLEMENTATION:-rmw_fastrtps_cpp}"
# numba's on-disk cache of compiled kernels (warm starts), kept out of the source tree. numba does
# not notice when a function called by a cached kernel changes, so the directory is keyed on a hash
# of the packages' sources: any edit gives a fresh cache (tools/setup.sh prunes the old ones).
if [ -z "${NUMBA_CACHE_DIR:-}" ]; then
  _src_hash="$("$_ws_root/tools/numba_cache_key")"
  export NUMBA_CACHE_DIR="$_ws_root/.cache/numba/$_src_hash"
  unset _src_hash
fi
# A minimal `ros2 run` where no real ros2cli exists (ros2cli is not on PyPI).
if ! command -v ros2 >/dev/null 2>&1 || [ "$(command -v ros2)" = "$_ws_root/tools/bin/ros2" ]; then
  case ":$PATH:" in *":$_ws_root/tools/bin:"*) ;; *) export PATH="$_ws_root/tools/bin:$PATH" ;; esac
fi
unset _ws_root
