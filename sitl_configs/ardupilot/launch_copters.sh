#!/usr/bin/env bash
# Start N ArduCopter SITL instances for Labyrinth, or stop the ones this script started.
#
#   launch_copters.sh N --home LAT,LON,ALT,HDG [--binary PATH] [--ids d1,d2,...]
#                       [--homes MISSIONS_DIR] [--run-dir DIR] [--model MODEL] [--speedup X]
#                       [--instance K] [--params FILE] [--keep-eeprom]
#   launch_copters.sh stop [--run-dir DIR]
#
# Copter i (0-based) is SITL instance K+i (K: --instance, default 0): `-I K+i`, sysid i+1
# (MAV_SYSID and SYSID_THISMAV), MAVLink SERIAL0 on TCP 5760+10*(K+i) (SERIAL1, SERIAL2 on
# 5762+10*(K+i), 5763+10*(K+i)) without waiting for a client (`--serial0 tcp:0`), in
# RUN_DIR/copter-i (eeprom, logs, stdout), in its own session (setsid) so it outlives this
# script. PATH is the `arducopter` binary or `sim_vehicle.py`; without --binary the script
# looks in $ARDUPILOT_HOME (build/sitl/bin/arducopter first, Tools/autotest/sim_vehicle.py
# otherwise). With --homes, instance i starts where drone ID_i's mission begins (row 0 of
# MISSIONS_DIR/ID_i.waypoints, as written by `fleet missions`), heading HDG from --home.
# --params FILE: more parameters for every instance, loaded after Labyrinth's defaults (e.g.
# sitl_configs/ardupilot/wind-gps-noise.parm: wind, turbulence and GPS error).
# Prints the `--vehicle` arguments for `fleet upload` / `fleet run`.
set -euo pipefail

here="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
prog="$(basename "$0")"
run_dir="${PWD}/sitl-run"

# shellcheck source=../launch_common.sh
. "$here/../launch_common.sh"
usage() { sed -n '2,9p' "$0" | sed 's/^# \{0,1\}//' >&2; exit 2; }

[ $# -ge 1 ] || usage
[ "$1" = "stop" ] && { shift; stop_command copter "$@"; }

count="$1"; shift
[[ "$count" =~ ^[1-9][0-9]*$ ]] || die "N must be a positive integer, got '$count'"
home="" binary="" ids="" homes="" model="+" speedup="1" wipe=1 first=0 params=""
while [ $# -gt 0 ]; do
    case "$1" in
        --home|--binary|--ids|--homes|--run-dir|--model|--speedup|--instance|--params)
            [ $# -ge 2 ] || die "$1 needs a value" ;;&
        --home) home="$2"; shift 2 ;;
        --binary) binary="$2"; shift 2 ;;
        --ids) ids="$2"; shift 2 ;;
        --homes) homes="$2"; shift 2 ;;
        --run-dir) run_dir="$2"; shift 2 ;;
        --model) model="$2"; shift 2 ;;
        --speedup) speedup="$2"; shift 2 ;;
        --instance) first="$2"; shift 2 ;;
        --params) params="$2"; shift 2 ;;
        --keep-eeprom) wipe=0; shift ;;
        -h|--help) usage ;;
        *) die "unknown argument: $1" ;;
    esac
done

[[ "$home" =~ ^$num,$num,$num,$num$ ]] || die "--home must be LAT,LON,ALT,HDG (degrees, metres AMSL, degrees), got '$home'"
[[ "$speedup" =~ ^[0-9]+(\.[0-9]+)?$ ]] || die "--speedup must be a positive number, got '$speedup'"
[[ "$first" =~ ^[0-9]+$ ]] && [ $((5763 + 10 * (first + count - 1))) -le 65535 ] || \
    die "--instance must be an instance number 0..$(( (65535 - 5763) / 10 - count + 1 )), got '$first'"

drone_ids "$count" "$ids"
if [ -n "$params" ]; then
    [ -f "$params" ] || die "--params: no such file: $params"
    params="$(cd "$(dirname "$params")" && pwd)/$(basename "$params")"  # SITL runs in its own directory
fi

# Instance i's home: --home, or the home row of its drone's mission file.
instance_home() {
    local row
    if [ -z "$homes" ]; then echo "$home"; return; fi
    row="$(mission_home "$homes" "$1")" || exit 2
    echo "$row,${home##*,}"
}

if [ -z "$binary" ]; then
    [ -n "${ARDUPILOT_HOME:-}" ] || die "give --binary PATH or set ARDUPILOT_HOME to your ArduPilot checkout"
    if [ -x "$ARDUPILOT_HOME/build/sitl/bin/arducopter" ]; then
        binary="$ARDUPILOT_HOME/build/sitl/bin/arducopter"
    elif [ -f "$ARDUPILOT_HOME/Tools/autotest/sim_vehicle.py" ]; then
        binary="$ARDUPILOT_HOME/Tools/autotest/sim_vehicle.py"
    else
        die "neither build/sitl/bin/arducopter nor Tools/autotest/sim_vehicle.py under ARDUPILOT_HOME=$ARDUPILOT_HOME (build with: ./waf configure --board sitl && ./waf copter)"
    fi
fi
[ -f "$binary" ] || die "--binary: no such file: $binary"
binary="$(cd "$(dirname "$binary")" && pwd)/$(basename "$binary")"

# ArduPilot's own SITL copter defaults (sim_vehicle.py loads them itself).
ap_home="${ARDUPILOT_HOME:-}"
if [ -z "$ap_home" ] && [[ "$binary" == */build/sitl/bin/* ]]; then ap_home="${binary%/build/sitl/bin/*}"; fi
ap_defaults=""
if [ -n "$ap_home" ] && [ -f "$ap_home/Tools/autotest/default_params/copter.parm" ]; then
    # absolute: SITL runs in its instance's directory (ARDUPILOT_HOME=../shared/... is relative)
    ap_defaults="$(cd "$ap_home/Tools/autotest/default_params" && pwd)/copter.parm"
fi

mkdir -p "$run_dir"
run_dir="$(cd "$run_dir" && pwd)"
refuse_running copter

home_list=()
for id in "${id_list[@]}"; do home_list+=("$(instance_home "$id")"); done
# SITL that cannot bind its port exits at once: refuse before starting anything
for i in $(seq 0 $((count - 1))); do
    port=$((5760 + 10 * (first + i)))
    if (exec 3<>"/dev/tcp/127.0.0.1/$port") 2>/dev/null; then
        die "TCP 127.0.0.1:$port (instance $((first + i))) is in use, by another SITL or fleet sim? choose other instances with --instance K"
    fi
done

vehicles=()
for i in $(seq 0 $((count - 1))); do
    dir="$run_dir/copter-$i"
    mkdir -p "$dir"
    sysid=$((i + 1))
    instance=$((first + i))
    port=$((5760 + 10 * instance))
    ihome="${home_list[$i]}"
    printf '# Labyrinth SITL instance %d (%s)\nMAV_SYSID %d\nSYSID_THISMAV %d\n' \
        "$i" "${id_list[$i]}" "$sysid" "$sysid" > "$dir/sysid.parm"
    if [[ "$binary" == *sim_vehicle.py ]]; then
        args=(-v ArduCopter -f "$model" -I "$instance" --sysid "$sysid" --no-mavproxy
              "--custom-location=$ihome" --speedup "$speedup"
              "--add-param-file=$here/labyrinth-copter.parm" "--add-param-file=$dir/sysid.parm"
              -A "--serial0 tcp:0")
        [ -n "$params" ] && args+=("--add-param-file=$params")
        [ "$wipe" = 1 ] && args+=(-w)
    else
        defaults="$here/labyrinth-copter.parm,$dir/sysid.parm"
        [ -n "$params" ] && defaults="$defaults,$params"
        [ -n "$ap_defaults" ] && defaults="$ap_defaults,$defaults"
        args=(--model "$model" --speedup "$speedup" --home "$ihome" -I "$instance"
              --serial0 tcp:0 --defaults "$defaults")
        [ "$wipe" = 1 ] && args+=(-w)
    fi
    launcher=("$binary")
    [[ "$binary" == *.py && ! -x "$binary" ]] && launcher=(python3 "$binary")
    (
        cd "$dir" || exit 1
        setsid "${launcher[@]}" "${args[@]}" < /dev/null > "$dir/sitl.log" 2>&1 &
        echo $! > "$dir/pid"
    )
    echo "$binary" > "$dir/command"
    echo "started ${id_list[$i]}: instance $instance, sysid $sysid, home $ihome, tcp:127.0.0.1:$port (pid $(cat "$dir/pid"), log $dir/sitl.log)"
    vehicles+=("--vehicle ${id_list[$i]}=tcp:127.0.0.1:$port")
done

# SITL that cannot load its defaults or parameters PANICs at once and spins without a heartbeat:
# stop them all and say why, rather than leave `fleet run` to time out
for _ in $(seq 15); do
    for i in $(seq 0 $((count - 1))); do
        log="$run_dir/copter-$i/sitl.log"
        if grep -q "PANIC" "$log" 2>/dev/null || ! kill -0 "$(cat "$run_dir/copter-$i/pid")" 2>/dev/null; then
            stop_instances copter > /dev/null
            die "copter-$i did not start: $(grep -m1 "PANIC" "$log" 2>/dev/null || tail -n1 "$log" 2>/dev/null) (log $log)"
        fi
    done
    sleep 0.1
done

[ -z "$ap_defaults" ] && [[ "$binary" != *sim_vehicle.py ]] && \
    echo "note: ArduPilot's default_params/copter.parm not found (set ARDUPILOT_HOME); using only Labyrinth's defaults" >&2
# Say where the instances really listen (stock ArduPilot's TCP server binds INADDR_ANY, a patched
# one 127.0.0.1), once each has opened its SERIAL0 port (within a second of its start)
for _ in $(seq 50); do
    scopes=""
    for i in $(seq 0 $((count - 1))); do scopes+=" $(listen_scope $((5760 + 10 * (first + i))))"; done
    [[ "$scopes" == *none* ]] || break
    sleep 0.1
done
case "$scopes" in
    *all*) echo "note: SITL listens on all interfaces (ArduPilot's TCP server binds INADDR_ANY); connect via 127.0.0.1 and firewall ports $((5760 + 10 * first))-$((5763 + 10 * (first + count - 1))) on shared hosts" >&2 ;;
    *other*) echo "note: SITL listens on an address other than 127.0.0.1 (see ss -ltnp); connect via 127.0.0.1" >&2 ;;
    *none*) echo "note: SITL had not opened all its TCP ports yet: where it listens was not checked (stock ArduPilot binds all interfaces)" >&2 ;;
    *) echo "note: SITL listens on 127.0.0.1 only" >&2 ;;
esac
echo "note: uploads are refused (NO_SPACE) for ~1 s after boot; arming needs ~40 s (EKF origin, GPS)" >&2
echo "stop them with: $0 stop --run-dir $run_dir"
echo "${vehicles[*]}"
