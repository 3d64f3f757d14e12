#!/usr/bin/env bash
# Start N PX4 SITL quadrotors with SIH physics for Labyrinth, or stop the ones this script started.
#
#   launch_px4.sh N --home LAT,LON,ALT [--px4 DIR] [--ids d1,d2,...] [--homes MISSIONS_DIR]
#                   [--run-dir DIR] [--instance I] [--keep-eeprom]
#   launch_px4.sh stop [--run-dir DIR]
#
# DIR holds PX4's bin/px4 and etc/: a PX4-Autopilot build (build/px4_sitl_default, or the
# checkout itself) or a packaged build; without --px4 the script uses $PX4_SITL_DIR. Drone k
# (0-based) runs as PX4 instance I+k (`-i`, default I=0): sysid I+k+1, its ground-station link
# on UDP 127.0.0.1:18570+I+k sending to 127.0.0.1:14550, in RUN_DIR/px4-(I+k) (eeprom,
# dataman, logs, output), in its own session (setsid) so it outlives this script. Indoor
# parameters come from px4-rc.params beside this script. With --homes, drone k starts where its
# mission begins (row 0 of MISSIONS_DIR/ID_k.waypoints, as written by `fleet missions`).
# Prints the link options for `fleet upload` / `fleet run`.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
prog="$(basename "$0")"
run_dir="${PWD}/px4-run"

# shellcheck source=../launch_common.sh
. "$here/../launch_common.sh"
usage() { sed -n '2,7p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }

[ $# -ge 1 ] || usage
[ "$1" = "stop" ] && { shift; stop_command px4 "$@"; }

count="$1"; shift
[[ "$count" =~ ^[1-9][0-9]*$ ]] || die "N must be a positive integer, got '$count'"
home="" px4="${PX4_SITL_DIR:-}" ids="" homes="" first=0 wipe=1
while [ $# -gt 0 ]; do
    case "$1" in
        --home|--px4|--ids|--homes|--run-dir|--instance)
            [ $# -ge 2 ] || die "$1 needs a value" ;;&
        --home) home="$2"; shift 2 ;;
        --px4) px4="$2"; shift 2 ;;
        --ids) ids="$2"; shift 2 ;;
        --homes) homes="$2"; shift 2 ;;
        --run-dir) run_dir="$2"; shift 2 ;;
        --instance) first="$2"; shift 2 ;;
        --keep-eeprom) wipe=0; shift ;;
        -h|--help) usage ;;
        *) die "unknown argument: $1" ;;
    esac
done

[[ "$home" =~ ^$num,$num,$num$ ]] || die "--home must be LAT,LON,ALT (degrees, metres AMSL), got '$home'"
[[ "$first" =~ ^[0-9]+$ ]] || die "--instance must be a whole number, got '$first'"

drone_ids "$count" "$ids"

[ -n "$px4" ] || die "give --px4 DIR (a PX4 SITL build: bin/px4 and etc/) or set PX4_SITL_DIR"
if [ -f "$px4/build/px4_sitl_default/bin/px4" ]; then px4="$px4/build/px4_sitl_default"; fi
[ -f "$px4/bin/px4" ] && [ -d "$px4/etc/init.d-posix" ] || \
    die "--px4 $px4: no bin/px4 and etc/init.d-posix there (build one with: make px4_sitl)"
px4="$(cd "$px4" && pwd)"
[ -f "$px4/etc/init.d-posix/airframes/10040_sihsim_quadx" ] || \
    die "$px4 has no SIH quadrotor airframe (etc/init.d-posix/airframes/10040_sihsim_quadx)"

mkdir -p "$run_dir"
run_dir="$(cd "$run_dir" && pwd)"
refuse_running px4
home_list=()
for id in "${id_list[@]}"; do
    if [ -z "$homes" ]; then home_list+=("$home"); else home_list+=("$(mission_home "$homes" "$id")"); fi
done

# PX4 runs its modules as `px4-<module>` links to its binary, found on the PATH it puts its own
# folder on: make them here (a copied build may have lost them, and its folder may be read-only).
bin="$run_dir/bin"
rm -rf "$bin"; mkdir -p "$bin"
ln -s "$px4/bin/px4" "$bin/px4"
ln -s "$px4/bin/px4-alias.sh" "$bin/px4-alias.sh"
for module in $(grep -o "'px4-[A-Za-z0-9_]*" "$px4/bin/px4-alias.sh" | tr -d "'" | sort -u); do
    ln -s px4 "$bin/$module"
done

sysids=()
for k in $(seq 0 $((count - 1))); do
    i=$((first + k))
    dir="$run_dir/px4-$i"
    mkdir -p "$dir"
    [ "$wipe" = 1 ] && rm -rf "$dir/eeprom" "$dir/dataman"
    IFS=, read -r lat lon alt <<< "${home_list[$k]}"
    (
        cd "$dir" || exit 1
        PATH="$bin:$here:$PATH" PX4_SIM_MODEL=sihsim_quadx PX4_SIMULATOR=sihsim PX4_SYS_AUTOSTART=10040 \
            PX4_HOME_LAT="$lat" PX4_HOME_LON="$lon" PX4_HOME_ALT="$alt" \
            setsid "$bin/px4" -d "$px4/etc" -s etc/init.d-posix/rcS -i "$i" -w "$dir" \
            < /dev/null > "$dir/px4.log" 2>&1 &
        echo $! > "$dir/pid"
    )
    echo "$bin/px4" > "$dir/command"
    sysid=$((i + 1))
    echo "started ${id_list[$k]}: instance $i, sysid $sysid, home $lat,$lon,$alt, ground link udp 127.0.0.1:$((18570 + i)) -> 14550 (pid $(cat "$dir/pid"), log $dir/px4.log)"
    sysids+=("--sysid ${id_list[$k]}=$sysid")
done

echo "note: every instance sends to UDP 127.0.0.1:14550; one udpin:127.0.0.1:14550 hears them all (PX4 then answers the first ground station it heard)" >&2
echo "note: a position and home come ~8 s after start; fleet run's pre-flight waits for them" >&2
echo "stop them with: $0 stop --run-dir $run_dir"
echo "--connect udpin:127.0.0.1:14550 ${sysids[*]}"
