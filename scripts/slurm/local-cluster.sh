#!/usr/bin/env bash
# A real single-node Slurm on this machine, for trying sweeps on Slurm and for the Slurm test.
#
#   scripts/slurm/local-cluster.sh install   # apt-get install slurmctld slurmd slurm-client munge
#   scripts/slurm/local-cluster.sh start     # install if needed, configure, start munged, slurmctld, slurmd
#   scripts/slurm/local-cluster.sh stop      # stop the three daemons (by the pids they wrote)
#   scripts/slurm/local-cluster.sh status    # exit 0 when the node answers and is usable
#
# Debian's packages (Slurm 22.05 on Debian 12), as root, without systemd: the daemons are started
# directly. `start` is idempotent: with the cluster up it only checks it. The configuration is
# written to /etc/slurm/slurm.conf (one node, this host, all its CPUs; one partition `urt`).
# See docs/cluster.md.
set -euo pipefail

CONF_DIR=/etc/slurm
CONF=$CONF_DIR/slurm.conf
MUNGE_KEY=/etc/munge/munge.key
RUN=/run/urt-slurm
CTLD_PID=$RUN/slurmctld.pid
SLURMD_PID=$RUN/slurmd.pid
MUNGE_PID=/run/munge/munged.pid
LOG=/var/log/slurm

say() { echo "local-cluster: $*" >&2; }
die() { say "$*"; exit 1; }

need_root() { [ "$(id -u)" = 0 ] || die "must run as root (it installs packages and starts daemons)"; }

# alive PIDFILE NAME: the pid in PIDFILE runs and is NAME (a stale file whose pid was reused by
# another process after a reboot or a kill does not count).
alive() {
    local p
    [ -f "$1" ] && p=$(cat "$1") && [ -n "$p" ] && kill -0 "$p" 2>/dev/null &&
        [ "$(cat "/proc/$p/comm" 2>/dev/null)" = "$2" ]
}

have_slurm() { command -v slurmctld >/dev/null && command -v slurmd >/dev/null && command -v sbatch >/dev/null && command -v munged >/dev/null; }

install() {
    need_root
    if have_slurm; then return 0; fi
    say "installing slurmctld slurmd slurm-client munge"
    . "$(dirname "$0")/../lib/apt.sh"
    apt_install --recommends local-cluster slurmctld slurmd slurm-client munge >/dev/null ||
        die "apt-get could not install slurmctld, slurmd, slurm-client and munge"
}

node_state() { timeout 10 sinfo -h -N -o '%T' 2>/dev/null | head -1; }

status() {
    have_slurm || return 1
    alive "$CTLD_PID" slurmctld && alive "$SLURMD_PID" slurmd || return 1
    case "$(node_state)" in idle*|mixed*|allocated*|completing*) return 0 ;; *) return 1 ;; esac
}

write_conf() {
    local host cpus
    host=$(hostname -s)
    cpus=$(nproc)
    mkdir -p "$CONF_DIR" "$RUN" "$LOG" /var/spool/slurmctld /var/spool/slurmd
    cat > "$CONF.tmp" <<CONF
# Written by scripts/slurm/local-cluster.sh: one node, this host.
ClusterName=urt
SlurmctldHost=$host
SlurmUser=root
AuthType=auth/munge
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU
SchedulerType=sched/backfill
MpiDefault=none
ReturnToService=2
JobRequeue=1
KillWait=5
MinJobAge=600
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=$CTLD_PID
SlurmdPidFile=$SLURMD_PID
SlurmctldLogFile=$LOG/slurmctld.log
SlurmdLogFile=$LOG/slurmd.log
JobAcctGatherType=jobacct_gather/none
AccountingStorageType=accounting_storage/none
NodeName=$host CPUs=$cpus State=UNKNOWN
PartitionName=urt Nodes=$host Default=YES MaxTime=INFINITE State=UP
CONF
    mv "$CONF.tmp" "$CONF"
}

start_munge() {
    if alive "$MUNGE_PID" munged; then return 0; fi
    if [ ! -s "$MUNGE_KEY" ]; then
        mkdir -p /etc/munge
        if command -v mungekey >/dev/null; then mungekey -c -f -k "$MUNGE_KEY"; else dd if=/dev/urandom of="$MUNGE_KEY" bs=1 count=1024 2>/dev/null; fi
    fi
    chown munge:munge "$MUNGE_KEY"
    chmod 0400 "$MUNGE_KEY"
    mkdir -p /run/munge /var/log/munge /var/lib/munge
    chown munge:munge /run/munge /var/log/munge /var/lib/munge
    if command -v runuser >/dev/null; then
        runuser -u munge -- munged --force
    else
        su -s /bin/sh munge -c "munged --force"
    fi
}

start() {
    need_root
    if status; then say "already up: $(hostname -s) $(node_state)"; return 0; fi
    install
    start_munge
    write_conf
    if ! alive "$CTLD_PID" slurmctld; then
        slurmctld -c || true   # -c: clear state left by an earlier run (no jobs survive a restart)
    fi
    for _ in $(seq 1 50); do alive "$CTLD_PID" slurmctld && break; sleep 0.2; done
    alive "$CTLD_PID" slurmctld || die "slurmctld did not start (see $LOG/slurmctld.log)"
    if ! alive "$SLURMD_PID" slurmd; then slurmd; fi
    for _ in $(seq 1 100); do
        case "$(node_state)" in
            idle*|mixed*|allocated*) say "up: $(hostname -s) $(node_state), $(nproc) CPUs"; return 0 ;;
            down*|drain*) scontrol update NodeName="$(hostname -s)" State=RESUME >/dev/null 2>&1 || true ;;
        esac
        sleep 0.3
    done
    die "the node did not become idle (sinfo: $(node_state); see $LOG/)"
}

stop_pid() {
    local f=$1 name=$2
    if alive "$f" "$name"; then
        local p; p=$(cat "$f")
        kill "$p" 2>/dev/null || true
        for _ in $(seq 1 50); do kill -0 "$p" 2>/dev/null || break; sleep 0.1; done
        kill -0 "$p" 2>/dev/null && kill -9 "$p" 2>/dev/null || true
        say "stopped $name ($p)"
    fi
    rm -f "$f"
}

stop() {
    need_root
    stop_pid "$SLURMD_PID" slurmd
    stop_pid "$CTLD_PID" slurmctld
    stop_pid "$MUNGE_PID" munged
}

case "${1:-}" in
    install) install ;;
    start) start ;;
    stop) stop ;;
    status) if status; then echo "up: $(node_state)"; else echo "down"; exit 1; fi ;;
    *) echo "usage: $0 install|start|stop|status" >&2; exit 2 ;;
esac
