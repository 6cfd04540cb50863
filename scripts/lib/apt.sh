# Sourced by the install scripts that take Debian packages (scripts/browser/install-chromium.sh,
# scripts/bench/install-gungraun.sh, scripts/slurm/local-cluster.sh, scripts/fmpy/setup.sh):
#
#   apt_install [--recommends] WHO PKG...
#
# installs PKG... with apt-get as root, or through `sudo -n` when not root. The package lists
# are refreshed first only when a package has no install candidate, so that a machine with warm
# lists stays offline; when the install fails on lists that were not refreshed (stale lists
# name files the mirror no longer has), they are refreshed and the install tried once more.
# Recommended packages are left out unless --recommends is given. Waits up to 10 minutes for
# another apt-get or dpkg to let go of its lock (.ci/run runs pip beside the apt chain).
# Returns 1, with a message starting with WHO, when apt-get is missing or the user is neither
# root nor has sudo; otherwise apt-get's status.
apt_install() {
    local recommends=(--no-install-recommends)
    if [ "${1:-}" = --recommends ]; then
        recommends=()
        shift
    fi
    local who=$1 pkg updated=0
    shift
    local apt=(env DEBIAN_FRONTEND=noninteractive apt-get -q -o DPkg::Lock::Timeout=600)
    if ! command -v apt-get >/dev/null 2>&1; then
        echo "$who: apt-get not found; install $* by hand" >&2
        return 1
    fi
    if [ "$(id -u)" -ne 0 ]; then
        if ! command -v sudo >/dev/null 2>&1; then
            echo "$who: must run as root (or with sudo) to install $*" >&2
            return 1
        fi
        apt=(sudo -n "${apt[@]}")
    fi
    for pkg in "$@"; do
        if ! apt-cache policy "$pkg" 2>/dev/null | grep -q 'Candidate: [0-9]'; then
            "${apt[@]}" update || return
            updated=1
            break
        fi
    done
    "${apt[@]}" install -y "${recommends[@]}" "$@" && return
    [ "$updated" = 0 ] || return 1
    echo "$who: apt-get install failed on the lists as they were; refreshing them and trying again" >&2
    "${apt[@]}" update && "${apt[@]}" install -y "${recommends[@]}" "$@"
}
