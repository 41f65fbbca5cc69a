#!/usr/bin/env bash
# Bring up a one-node SLURM cluster on this (Debian, root) machine, for CI and for trying
# profiles/slurm locally:  bash workflow/cluster/slurm-up.sh
#
# It installs munge, slurmctld, slurmd, slurmdbd and MariaDB, writes a slurm.conf whose one
# node is this host with its real core count and memory, and starts every daemon (through
# systemd where it runs, directly otherwise: CI containers have no init). Job accounting
# goes through slurmdbd because the executor plugin asks `sacct` for job states, and sacct
# without an accounting database only errors. Running it again changes nothing that is
# already up. It returns once `sinfo` reports the node usable, and prints how long it took.
#
# Settings (environment): A2_SLURM_CLUSTER (a2ci), A2_SLURM_PARTITION (standard, the name
# profiles/slurm asks for), A2_SLURM_ACCOUNT (a2ci), A2_SLURM_WAIT_S (120).
set -euo pipefail

CLUSTER=${A2_SLURM_CLUSTER:-a2ci}
PARTITION=${A2_SLURM_PARTITION:-standard}
ACCOUNT=${A2_SLURM_ACCOUNT:-a2ci}
WAIT_S=${A2_SLURM_WAIT_S:-120}
HOST=$(hostname -s)
CONF=/etc/slurm
DB_PASS_FILE=$CONF/.a2-dbpass
START=$(date +%s)

say() { echo "[slurm-up $(($(date +%s) - START))s] $*"; }
die() { echo "[slurm-up] FAILED: $*" >&2; exit 1; }
have_systemd() { [ -d /run/systemd/system ]; }
running() { pgrep -x "$1" >/dev/null; }

install_packages() {
  local missing=()
  for cmd in munged slurmctld slurmd slurmdbd mariadbd sinfo sacct; do
    command -v "$cmd" >/dev/null || missing+=("$cmd")
  done
  [ ${#missing[@]} -eq 0 ] && { say "packages already installed"; return; }
  say "installing packages (missing: ${missing[*]})"
  # A fresh machine may have no package lists yet: refresh them once before installing.
  apt-get update -qq >/tmp/a2-slurm-apt.log 2>&1 || { tail -20 /tmp/a2-slurm-apt.log >&2; die "apt-get update"; }
  # No policy-rc.d games: the package scripts may or may not start daemons; we start them below.
  DEBIAN_FRONTEND=noninteractive apt-get install -y -q --no-install-recommends \
    munge slurm-wlm slurmdbd slurm-client mariadb-server >>/tmp/a2-slurm-apt.log 2>&1 \
    || { tail -20 /tmp/a2-slurm-apt.log >&2; die "apt-get install (log: /tmp/a2-slurm-apt.log)"; }
}

# Start process $1 unless it already runs: systemd unit $2 where systemd is PID 1, else the
# command that follows (the daemons detach themselves).
start_daemon() {
  local name=$1 unit=$2; shift 2
  if running "$name"; then say "$name already running"; return; fi
  if have_systemd; then systemctl start "$unit"; else "$@"; fi
  local i; for i in $(seq 1 30); do running "$name" && { say "$name started"; return; }; sleep 1; done
  die "$name did not start (see /var/log/slurm/ or /var/log/munge/)"
}

start_munge() {
  if [ ! -s /etc/munge/munge.key ]; then
    # A single-node cluster needs only a local secret; mungekey ships with munge >= 0.5.14.
    mungekey --create --keyfile=/etc/munge/munge.key
  fi
  chown munge:munge /etc/munge/munge.key && chmod 0400 /etc/munge/munge.key
  mkdir -p /run/munge && chown munge:munge /run/munge
  start_daemon munged munge runuser -u munge -- /usr/sbin/munged
  munge -n | unmunge >/dev/null || die "munge cannot decode its own credential"
}

mysqld_detached() { setsid -f mysqld_safe >/tmp/a2-mysqld.log 2>&1; }

start_mariadb() {
  mkdir -p /run/mysqld && chown mysql:mysql /run/mysqld
  # mysqld_safe stays in the foreground, so it is detached; its child is mariadbd.
  start_daemon mariadbd mariadb mysqld_detached
  local i; for i in $(seq 1 30); do mysqladmin ping >/dev/null 2>&1 && break; sleep 1; done
  [ -s "$DB_PASS_FILE" ] || { head -c 18 /dev/urandom | base64 | tr -d '/+=' >"$DB_PASS_FILE"; chmod 600 "$DB_PASS_FILE"; }
  mysql -u root <<SQL || die "could not create the accounting database"
CREATE DATABASE IF NOT EXISTS slurm_acct_db;
CREATE USER IF NOT EXISTS 'slurm'@'localhost' IDENTIFIED BY '$(cat "$DB_PASS_FILE")';
ALTER USER 'slurm'@'localhost' IDENTIFIED BY '$(cat "$DB_PASS_FILE")';
GRANT ALL ON slurm_acct_db.* TO 'slurm'@'localhost';
SQL
}

# Install $2 as file $1 (mode $3, owner $4); print "changed" when its content differs.
put_file() {
  local dest=$1 text=$2 mode=$3 owner=$4
  if [ -f "$dest" ] && [ "$(cat "$dest")" = "$text" ]; then return; fi
  printf '%s\n' "$text" >"$dest" && chmod "$mode" "$dest" && chown "$owner" "$dest"
  echo changed
}

write_configs() {
  local cpus mem
  cpus=$(nproc)
  mem=$(free -m | awk '/^Mem:/ {print $2}')
  mkdir -p "$CONF" /var/spool/slurmctld /var/spool/slurmd /var/log/slurm
  chown slurm:slurm /var/spool/slurmctld /var/log/slurm
  # CR_CPU_Memory: CPUs and memory are what jobs are packed by, as on a real cluster;
  # linuxproc/task-none need no cgroup mounts, which CI containers rarely grant.
  # MinJobAge=300 keeps finished jobs visible to squeue/scontrol for 5 minutes.
  SLURM_CHANGED=$(put_file "$CONF/slurm.conf" "# Written by workflow/cluster/slurm-up.sh
ClusterName=$CLUSTER
SlurmctldHost=$HOST(127.0.0.1)
SlurmUser=slurm
AuthType=auth/munge
StateSaveLocation=/var/spool/slurmctld
SlurmdSpoolDir=/var/spool/slurmd
SlurmctldPidFile=/run/slurmctld.pid
SlurmdPidFile=/run/slurmd.pid
SlurmctldLogFile=/var/log/slurm/slurmctld.log
SlurmdLogFile=/var/log/slurm/slurmd.log
ProctrackType=proctrack/linuxproc
TaskPlugin=task/none
MpiDefault=none
SchedulerType=sched/backfill
SelectType=select/cons_tres
SelectTypeParameters=CR_CPU_Memory
ReturnToService=2
MinJobAge=300
KillWait=10
AccountingStorageType=accounting_storage/slurmdbd
AccountingStorageHost=localhost
AccountingStoreFlags=job_comment
JobAcctGatherType=jobacct_gather/linux
JobAcctGatherFrequency=10
JobCompType=jobcomp/none
NodeName=$HOST NodeAddr=127.0.0.1 CPUs=$cpus RealMemory=$mem State=UNKNOWN
PartitionName=$PARTITION Nodes=$HOST Default=YES MaxTime=INFINITE State=UP" 644 root:root)
  DBD_CHANGED=$(put_file "$CONF/slurmdbd.conf" "# Written by workflow/cluster/slurm-up.sh
AuthType=auth/munge
DbdHost=localhost
SlurmUser=slurm
PidFile=/run/slurmdbd.pid
LogFile=/var/log/slurm/slurmdbd.log
StorageType=accounting_storage/mysql
StorageHost=localhost
StorageUser=slurm
StoragePass=$(cat "$DB_PASS_FILE")
StorageLoc=slurm_acct_db" 600 slurm:slurm)
  say "slurm.conf: node $HOST, CPUs=$cpus, RealMemory=${mem} MB, partition $PARTITION"
}

start_slurm() {
  [ -n "$DBD_CHANGED" ] && running slurmdbd && say "slurmdbd.conf changed: restart slurmdbd by hand"
  start_daemon slurmdbd slurmdbd /usr/sbin/slurmdbd
  local i; for i in $(seq 1 30); do sacctmgr -n list cluster >/dev/null 2>&1 && break; sleep 1; done
  # Registering the cluster before slurmctld starts lets it connect on its first try.
  sacctmgr -i -Q add cluster "$CLUSTER" >/dev/null 2>&1 || true
  sacctmgr -i -Q add account "$ACCOUNT" cluster="$CLUSTER" description="a2 CI" >/dev/null 2>&1 || true
  sacctmgr -i -Q add user root account="$ACCOUNT" defaultaccount="$ACCOUNT" >/dev/null 2>&1 || true
  sacctmgr -i -Q modify user root set defaultaccount="$ACCOUNT" >/dev/null 2>&1 || true
  sacctmgr -n -P list assoc user=root account="$ACCOUNT" format=account | grep -qx "$ACCOUNT" \
    || die "account $ACCOUNT has no association for root"
  # A slurmctld that was already up must re-read a changed slurm.conf; a new one reads it anyway.
  if [ -n "$SLURM_CHANGED" ] && running slurmctld; then scontrol reconfigure && say "slurm.conf changed: reconfigured"; fi
  start_daemon slurmctld slurmctld /usr/sbin/slurmctld
  start_daemon slurmd slurmd /usr/sbin/slurmd
}

wait_for_node() {
  local state i
  for i in $(seq 1 "$WAIT_S"); do
    state=$(sinfo -h -N -n "$HOST" -o %T 2>/dev/null | head -1 || true)
    case $state in
      idle | mixed | allocated | completing) say "node $HOST is $state"; return ;;
      down* | drain*) scontrol update nodename="$HOST" state=resume 2>/dev/null || true ;;
    esac
    sleep 1
  done
  sinfo -N -l >&2 || true
  die "node $HOST not usable after ${WAIT_S}s (state: ${state:-none}); see /var/log/slurm/"
}

main() {
  [ "$(id -u)" -eq 0 ] || die "run as root"
  export PATH=$PATH:/usr/sbin:/sbin
  install_packages
  start_munge
  start_mariadb
  write_configs
  start_slurm
  wait_for_node
  sinfo
  echo "[slurm-up] SLURM is up in $(($(date +%s) - START)) s"
}

main "$@"
