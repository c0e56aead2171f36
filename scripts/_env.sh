# Sourced by every script: repository root, the virtual environment, and DDS kept on this machine.
# Each run gets a ROS_DOMAIN_ID of its own (from its PID) so that parallel runs do not hear each other;
# LRM_DOMAIN_ID pins one when needed.
LRM_ROOT="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
LRM_VENV="$LRM_ROOT/.venv"
export ROS_AUTOMATIC_DISCOVERY_RANGE=LOCALHOST
export ROS_DOMAIN_ID="${LRM_DOMAIN_ID:-$(( $$ % 200 + 1 ))}"
export PYTHONUNBUFFERED=1
