# Shell functions the SITL launchers share (ardupilot/launch_copters.sh, px4/launch_px4.sh),
# sourced by them. They read the caller's `prog` and `run_dir`.

num='-?[0-9]+(\.[0-9]+)?'

die() { echo "$prog: error: $*" >&2; exit 2; }

# drone_ids COUNT [IDS]: sets id_list to IDS (comma-separated, COUNT names) or d1..dCOUNT.
drone_ids() {
    if [ -n "${2:-}" ]; then
        IFS=, read -r -a id_list <<< "$2"
        [ "${#id_list[@]}" -eq "$1" ] || die "--ids names ${#id_list[@]} drones but N is $1"
    else
        id_list=(); for i in $(seq 1 "$1"); do id_list+=("d$i"); done
    fi
}

# mission_home DIR ID: LAT,LON,ALT of row 0 (home) of DIR/ID.waypoints, as `fleet missions` writes it.
mission_home() {
    local file="$1/$2.waypoints" row
    [ -f "$file" ] || die "--homes: no mission file $file (wrong --ids?)"
    row="$(awk -F'\t' 'NR == 2 && $1 == "0" { print $9 "," $10 "," $11 }' "$file")"
    [[ "$row" =~ ^$num,$num,$num$ ]] || die "--homes: $file has no home row 0"
    echo "$row"
}

# listen_scope PORT: where a TCP server listens on PORT, from /proc/net/tcp{,6}: "loopback"
# (127.0.0.1 or ::1 only), "all" (0.0.0.0 or ::), "other" (some other address) or "none".
listen_scope() {
    local addrs
    addrs="$(awk -v port="$(printf '%04X' "$1")" \
        'FNR > 1 && $4 == "0A" { split($2, a, ":"); if (a[2] == port) print a[1] }' \
        /proc/net/tcp /proc/net/tcp6 2>/dev/null || true)"
    if [ -z "$addrs" ]; then echo none
    elif grep -qE '^0+$' <<< "$addrs"; then echo all
    elif ! grep -qvE '^(0100007F|0{24}01000000)$' <<< "$addrs"; then echo loopback
    else echo other
    fi
}

# refuse_running PREFIX: stops the script when RUN_DIR/PREFIX-*/pid names a live process.
refuse_running() {
    local f
    for f in "$run_dir/$1"-*/pid; do
        [ -e "$f" ] && kill -0 "$(cat "$f")" 2>/dev/null && die "instances from an earlier start are still running: $prog stop --run-dir $run_dir"
    done
    return 0
}

# stop_instances PREFIX: SIGTERM (SIGKILL after 5 s) to the session of each RUN_DIR/PREFIX-*/pid
# still running the command recorded beside it (pids get reused).
stop_instances() {
    [ -d "$run_dir" ] || die "no run directory $run_dir"
    local stopped=0 f pid cmd
    for f in "$run_dir/$1"-*/pid; do
        [ -e "$f" ] || continue
        pid="$(cat "$f")"
        cmd="$(cat "${f%pid}command" 2>/dev/null || true)"
        if [ -n "$cmd" ] && kill -0 "$pid" 2>/dev/null && ps -p "$pid" -o command= | grep -qF -- "$cmd"; then
            kill -TERM -- "-$pid" 2>/dev/null || kill -TERM "$pid" 2>/dev/null || true
            for _ in $(seq 50); do kill -0 "$pid" 2>/dev/null || break; sleep 0.1; done
            if kill -0 "$pid" 2>/dev/null; then
                kill -KILL -- "-$pid" 2>/dev/null || kill -KILL "$pid" 2>/dev/null || true
            fi
            echo "stopped $(basename "$(dirname "$f")") (pid $pid)"
            stopped=$((stopped + 1))
        fi
        rm -f "$f"
    done
    echo "$stopped instance(s) stopped"
}

# stop_command PREFIX ARGS...: the `stop [--run-dir DIR]` subcommand; exits.
stop_command() {
    local prefix="$1"; shift
    while [ $# -gt 0 ]; do
        case "$1" in
            --run-dir) [ $# -ge 2 ] || die "--run-dir needs a value"; run_dir="$2"; shift 2 ;;
            *) die "unknown argument for stop: $1" ;;
        esac
    done
    stop_instances "$prefix"
    exit 0
}
