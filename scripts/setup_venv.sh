#!/usr/bin/env bash
# Create or refresh ./.venv from requirements.txt and install this source tree into it, editable.
# Idempotent: a stamp holding the hash of requirements.txt and the repo path skips work when unchanged.
set -euo pipefail
repo="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
venv="${SADDLE_VENV:-$repo/.venv}"
python="${PYTHON:-python3}"
stamp="$venv/.saddle_planner_stamp"
want="$( (cat "$repo/requirements.txt" "$repo/setup.py"; echo "$repo") | sha256sum | cut -d' ' -f1)"
if [ -f "$stamp" ] && [ "$(cat "$stamp")" = "$want" ]; then
  exit 0
fi
echo "setting up $venv (one-off, about a minute)" >&2
"$python" -m venv "$venv"
"$venv/bin/python" -m pip install --quiet --upgrade pip
"$venv/bin/python" -m pip install --quiet -r "$repo/requirements.txt"
# An editable install of this source tree: `import saddle_planner` reads the tree itself, and
# the console scripts (gait, planner, replay, speed_profile) are in $venv/bin.
site="$("$venv/bin/python" -c 'import sysconfig; print(sysconfig.get_paths()["purelib"])')"
rm -f "$site/saddle_planner_source.pth"
"$venv/bin/python" -m pip install --quiet --no-deps --editable "$repo"
echo "$want" > "$stamp"
