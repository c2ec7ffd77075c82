#!/usr/bin/env bash
# Run a command inside a private network namespace holding only loopback, so DDS / ROS 2 traffic
# of the tests never reaches the host network. As root: `unshare -n`; otherwise a user namespace
# (`unshare -rn`). If neither works, the command runs as is with LIVE_BT_NO_PRIVATE_NET=1 set,
# and the tests that need DDS skip, saying why.
set -euo pipefail
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${ROS_DOMAIN_ID:-42}"
inner='ip link set lo up 2>/dev/null || true; export LIVE_BT_PRIVATE_NET=1; exec "$@"'
if [ "$(id -u)" = 0 ] && unshare -n true 2>/dev/null; then
  exec unshare -n bash -c "$inner" bash "$@"
elif unshare -rn true 2>/dev/null; then
  exec unshare -rn bash -c "$inner" bash "$@"
fi
echo "private_net.sh: cannot make a network namespace; DDS tests will skip" >&2
export LIVE_BT_NO_PRIVATE_NET=1
exec "$@"
