"""A real, throw-away, single-node SLURM cluster for the integration tests.

Debian's ``slurm-wlm`` (slurmctld + slurmd), ``slurmdbd`` with a private
MariaDB for accounting (the Snakemake SLURM executor plugin asks ``sacct``
for job states) and ``munge`` for authentication.  Everything -- configs,
munge key, MariaDB datadir, spool/state directories, logs -- lives under one
directory; no file under /etc is read or written, the system's services are
never touched.  The daemons run in the foreground (``-D`` / ``-F``) as child
processes of this Python process (there is no systemd on the test machines),
and :meth:`SlurmCluster.stop` ends exactly those processes, by process id.

Every wait has a timeout.  A start-up problem raises :class:`ClusterError`
whose message names the step that failed and carries the tail of every daemon
log, so a broken cluster shows up as a readable test failure, never a hang.

Use from pytest (see ``tests/test_slurm.py``) or by hand::

    .venv/bin/python tests/slurm/slurmcluster.py start /tmp/mycluster
    # ... prints the environment to use, e.g. SLURM_CONF=/tmp/mycluster/etc/slurm.conf,
    # and keeps the cluster running until Ctrl-C / SIGTERM.
"""

from __future__ import annotations

import argparse
import contextlib
import os
import pwd
import shutil
import signal
import socket
import subprocess
import sys
import textwrap
import time
from dataclasses import dataclass, field
from pathlib import Path

#: Debian packages providing the cluster (bookworm: SLURM 22.05, MariaDB 10.11).
PACKAGES = ("slurmctld", "slurmd", "slurm-client", "slurmdbd", "mariadb-server", "munge")

#: Executables the cluster needs -> the Debian package that provides each.
EXECUTABLES = {
    "slurmctld": "slurmctld",
    "slurmd": "slurmd",
    "slurmdbd": "slurmdbd",
    "sbatch": "slurm-client",
    "srun": "slurm-client",
    "sacct": "slurm-client",
    "sacctmgr": "slurm-client",
    "scontrol": "slurm-client",
    "sinfo": "slurm-client",
    "squeue": "slurm-client",
    "scancel": "slurm-client",
    "munged": "munge",
    "munge": "munge",
    "unmunge": "munge",
    "mariadbd": "mariadb-server",
    "mariadb-install-db": "mariadb-server",
    "mariadb": "mariadb-client",
    "mariadb-admin": "mariadb-client",
}

#: The account the tests submit under (registered with sacctmgr at start-up).
TEST_ACCOUNT = "granular_test"
TEST_PARTITION = "debug"

SBIN_DIRS = ("/usr/sbin", "/sbin", "/usr/local/sbin")

#: SLURM client commands that get a SLURM_CONF-pinning shim (see SlurmCluster._write_client_shims).
CLIENTS = ("sbatch", "srun", "salloc", "sacct", "sacctmgr", "squeue", "scancel", "scontrol",
           "sinfo", "sshare", "sstat", "sprio", "sreport")


class ClusterError(RuntimeError):
    """The test cluster could not be started (the message says where and shows the logs)."""


class Fatal(RuntimeError):
    """A client command reported a fatal error (bad configuration): waiting longer cannot help."""


def _raise_for(res) -> None:
    """Raise Fatal for 'fatal:' errors of a SLURM client, RuntimeError for other failures."""
    text = ((res.stderr or "") + (res.stdout or "")).strip()
    if "fatal:" in text:
        raise Fatal(text)
    raise RuntimeError(text)


class ClusterUnavailable(RuntimeError):
    """SLURM cannot be provided on this machine at all (reason in the message): tests skip."""


def _which(name: str) -> str | None:
    path = os.environ.get("PATH", "") + os.pathsep + os.pathsep.join(SBIN_DIRS)
    return shutil.which(name, path=path)


def missing_executables() -> list[str]:
    return [exe for exe in EXECUTABLES if _which(exe) is None]


def ensure_installed(log=print, timeout: float = 900.0) -> None:
    """Check that a test cluster is possible here; install the Debian packages if missing.

    Raises :class:`ClusterUnavailable` (with the reason) when it is not: not Linux, not
    root (slurmd must be), or packages missing and no apt-get / apt-get failing.
    """
    if not sys.platform.startswith("linux"):
        raise ClusterUnavailable(f"the SLURM test cluster needs Linux (this is {sys.platform})")
    if os.geteuid() != 0:
        # slurmd must be root to start jobs, and installing the packages needs root too
        raise ClusterUnavailable(f"the SLURM test cluster runs slurmd, which needs root "
                                 f"(running as uid {os.geteuid()})")
    missing = missing_executables()
    if not missing:
        return
    need = sorted({EXECUTABLES[m] for m in missing})
    what = f"missing {', '.join(missing)} (Debian packages {', '.join(need)})"
    apt = shutil.which("apt-get")
    if apt is None:
        raise ClusterUnavailable(f"{what}; no apt-get on this machine to install them")

    env = dict(os.environ, DEBIAN_FRONTEND="noninteractive")
    # Debian's maintainer scripts would start munge / mariadb as system services;
    # a policy-rc.d that denies service starts keeps the machine's services untouched.
    policy = Path("/usr/sbin/policy-rc.d")
    created_policy = False
    if not policy.exists():
        policy.write_text("#!/bin/sh\n# temporary, written by tests/slurm/slurmcluster.py\nexit 101\n")
        policy.chmod(0o755)
        created_policy = True
    install = [apt, "install", "-y", "-q", "--no-install-recommends",
               "-o", "DPkg::Lock::Timeout=300", *PACKAGES]
    t0 = time.monotonic()
    try:
        log(f"[slurm] installing {' '.join(PACKAGES)} with apt-get (one time) ...")
        res = _run_logged(install, env, timeout)
        if res.returncode != 0:
            log("[slurm] apt-get install failed; running apt-get update and retrying")
            _run_logged([apt, "update", "-q", "-o", "DPkg::Lock::Timeout=300"], env, timeout)
            res = _run_logged(install, env, timeout)
        if res.returncode != 0:
            raise ClusterUnavailable(
                f"{what}; `apt-get install` failed (rc {res.returncode}):\n{_tail_text(res.stdout, 30)}"
            )
    except subprocess.TimeoutExpired:
        raise ClusterUnavailable(f"{what}; apt-get did not finish within {timeout:.0f} s") from None
    finally:
        if created_policy:
            policy.unlink(missing_ok=True)
    still = missing_executables()
    if still:
        raise ClusterUnavailable(f"after installing {' '.join(PACKAGES)} still missing: {', '.join(still)}")
    log(f"[slurm] packages installed in {time.monotonic() - t0:.0f} s")


def _run_logged(cmd, env, timeout):
    return subprocess.run(cmd, env=env, stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                          text=True, timeout=timeout)


def _tail_text(text: str, n: int) -> str:
    lines = (text or "").rstrip("\n").splitlines()
    return "\n".join(lines[-n:])


def tail(path: Path, n: int = 25) -> str:
    try:
        with open(path, "rb") as fh:
            fh.seek(0, os.SEEK_END)
            size = fh.tell()
            fh.seek(max(0, size - 64 * 1024))
            data = fh.read().decode("utf-8", "replace")
    except FileNotFoundError:
        return "(no such file)"
    return _tail_text(data, n) or "(empty)"


def free_port() -> int:
    with contextlib.closing(socket.socket(socket.AF_INET, socket.SOCK_STREAM)) as s:
        s.bind(("127.0.0.1", 0))
        return s.getsockname()[1]


@dataclass
class Daemon:
    name: str
    proc: subprocess.Popen
    logs: list[Path]


@dataclass
class SlurmCluster:
    """A single-node cluster under ``root``.  ``start()``, use ``env``, ``stop()``."""

    root: Path
    cluster_name: str = "granular"
    partition: str = TEST_PARTITION
    account: str = TEST_ACCOUNT
    log: object = print
    cpus: int | None = None  # default: what slurmd -C detects
    real_memory_mb: int | None = None  # default: min(detected - 512, 8192)
    daemons: list[Daemon] = field(default_factory=list)
    timings: dict = field(default_factory=dict)

    def __post_init__(self):
        self.root = Path(self.root).resolve()
        self.etc = self.root / "etc"
        self.logdir = self.root / "log"
        self.rundir = self.root / "run"
        self.bindir = self.root / "bin"
        self.node = socket.gethostname().split(".")[0]
        self.ports = {}
        self.db_password = os.urandom(12).hex()

    # ------------------------------------------------------------------ paths / env
    @property
    def slurm_conf(self) -> Path:
        return self.etc / "slurm.conf"

    @property
    def munge_socket(self) -> Path:
        return self.rundir / "munge" / "munge.socket.2"

    @property
    def db_socket(self) -> Path:
        return self.rundir / "mysqld.sock"

    @property
    def env(self) -> dict:
        """Environment for SLURM client commands (sbatch, sacct, snakemake --executor slurm)."""
        env = dict(os.environ)
        env["SLURM_CONF"] = str(self.slurm_conf)
        path = str(self.bindir) + os.pathsep + env.get("PATH", "")
        for d in SBIN_DIRS:
            if d not in path.split(os.pathsep):
                path += os.pathsep + d
        env["PATH"] = path
        # Do not let a surrounding allocation (if the tests themselves run in SLURM) leak in.
        for k in list(env):
            if k.startswith(("SLURM_JOB", "SLURM_STEP", "SBATCH_", "SRUN_", "SALLOC_")):
                del env[k]
        return env

    def _write_client_shims(self) -> None:
        """Put SLURM client wrappers that pin SLURM_CONF first on the cluster's PATH.

        The SLURM executor's job step (snakemake-executor-plugin-slurm-jobstep) runs each job
        with every SLURM_* variable except the job id removed, SLURM_CONF included, so an
        ``srun`` inside a job would look for /etc/slurm/slurm.conf.  A real cluster has its
        configuration there; this one lives in a temporary directory, hence the shims.
        """
        self.bindir.mkdir(parents=True, exist_ok=True)
        for name in CLIENTS:
            real = _which(name)
            if real is None:
                continue
            shim = self.bindir / name
            shim.write_text(f"#!/bin/sh\n# test-cluster shim (tests/slurm/slurmcluster.py)\n"
                            f"SLURM_CONF='{self.slurm_conf}'; export SLURM_CONF\n"
                            f"exec '{real}' \"$@\"\n")
            shim.chmod(0o755)

    # ------------------------------------------------------------------ diagnostics
    def diagnostics(self, n: int = 25) -> str:
        parts = []
        for d in self.daemons:
            state = "running" if d.proc.poll() is None else f"EXITED rc={d.proc.returncode}"
            parts.append(f"--- {d.name} (pid {d.proc.pid}, {state})")
        logs = sorted(p for p in self.logdir.glob("*") if p.name != "mariadb-install-db.log") \
            if self.logdir.exists() else []
        for p in logs:
            parts.append(f"--- tail of {p}:\n{tail(p, n)}")
        return "\n".join(parts)

    def fail(self, step: str, detail: str = "") -> None:
        msg = f"SLURM test cluster: {step}"
        if detail:
            msg += f"\n{detail.rstrip()}"
        msg += f"\n\n===== daemon logs under {self.logdir} =====\n{self.diagnostics()}"
        raise ClusterError(msg)

    def run(self, *cmd, timeout: float = 30.0, check: bool = True, input: str | None = None):
        """Run a SLURM/munge/mariadb client command with the cluster's environment."""
        try:
            res = subprocess.run(list(map(str, cmd)), env=self.env, input=input, text=True,
                                 stdout=subprocess.PIPE, stderr=subprocess.PIPE, timeout=timeout)
        except subprocess.TimeoutExpired:
            self.fail(f"`{' '.join(map(str, cmd))}` did not return within {timeout:.0f} s")
        if check and res.returncode != 0:
            self.fail(f"`{' '.join(map(str, cmd))}` failed (rc {res.returncode})",
                      f"stdout:\n{res.stdout}\nstderr:\n{res.stderr}")
        return res

    def wait_for(self, what: str, predicate, timeout: float, interval: float = 0.5,
                 watch: tuple[str, ...] = ()) -> object:
        """Poll ``predicate()`` until it returns a truthy value; fail with logs after ``timeout``.

        ``watch`` names daemons whose death ends the wait at once (with their logs).
        """
        t0 = time.monotonic()
        last = None
        while True:
            for d in self.daemons:
                if d.name in watch and d.proc.poll() is not None:
                    self.fail(f"{d.name} exited (rc {d.proc.returncode}) while waiting for {what}")
            try:
                value = predicate()
            except ClusterError:
                raise
            except Fatal as exc:
                self.fail(f"fatal error while waiting for {what}", str(exc))
            except Exception as exc:  # keep polling; remember why
                value, last = None, exc
            if value:
                return value
            if time.monotonic() - t0 > timeout:
                self.fail(f"timed out after {timeout:.0f} s waiting for {what}",
                          f"last check: {last!r}" if last is not None else "")
            time.sleep(interval)

    # ------------------------------------------------------------------ start
    def start(self) -> "SlurmCluster":
        t0 = time.monotonic()
        for d in (self.etc, self.logdir, self.rundir, self.root / "state", self.root / "spool",
                  self.root / "tmp"):
            d.mkdir(parents=True, exist_ok=True)
        ports: list[int] = []
        while len(ports) < 4:
            p = free_port()
            if p not in ports:
                ports.append(p)
        self.ports = dict(zip(("slurmctld", "slurmd", "slurmdbd", "mysql"), ports))
        try:
            self._write_client_shims()
            self._start_munge()
            self._start_mariadb()
            self._write_slurm_conf()
            self._start_slurmdbd()
            self._register_accounting()
            self._start_slurmctld()
            self._start_slurmd()
        except BaseException:
            self.stop()
            raise
        self.timings["start_seconds"] = time.monotonic() - t0
        self.log(f"[slurm] cluster '{self.cluster_name}' up in {self.timings['start_seconds']:.1f} s "
                 f"(SLURM_CONF={self.slurm_conf})")
        return self

    def _spawn(self, name: str, cmd: list, logs: list[Path] = ()) -> Daemon:
        out = self.logdir / f"{name}.stdout"
        fh = open(out, "ab")
        setpriv = _which("setpriv")  # util-linux: SIGTERM to the daemon if we die (no orphans)
        if setpriv:
            cmd = [setpriv, "--pdeathsig", "TERM", *cmd]  # setpriv execs: same pid
        proc = subprocess.Popen(list(map(str, cmd)), stdout=fh, stderr=subprocess.STDOUT,
                                stdin=subprocess.DEVNULL, env=self.env, cwd=self.root,
                                start_new_session=True)
        fh.close()
        d = Daemon(name, proc, [out, *logs])
        self.daemons.append(d)
        self.log(f"[slurm] started {name} (pid {proc.pid})")
        return d

    # -- munge
    def _start_munge(self):
        mdir = self.root / "munge"
        mdir.mkdir(mode=0o700, exist_ok=True)
        (self.rundir / "munge").mkdir(mode=0o755, exist_ok=True)
        key = mdir / "munge.key"
        if not key.exists():
            mungekey = _which("mungekey")
            if mungekey:
                self.run(mungekey, "--create", f"--keyfile={key}")
            else:
                key.write_bytes(os.urandom(1024))
        key.chmod(0o600)
        if not key.exists() or key.stat().st_size < 32:
            self.fail(f"no usable munge key at {key}")
        self._spawn("munged", [
            _which("munged"), "--foreground", "--force",
            f"--socket={self.munge_socket}", f"--key-file={key}",
            f"--log-file={self.logdir / 'munged.log'}", f"--pid-file={mdir / 'munged.pid'}",
            f"--seed-file={mdir / 'munged.seed'}", "--num-threads=2",
        ])

        def munge_works():
            if not self.munge_socket.exists():
                return False
            cred = self.run(_which("munge"), "-n", "-S", self.munge_socket, check=False, timeout=10)
            if cred.returncode != 0:
                raise RuntimeError(cred.stderr.strip())
            back = self.run(_which("unmunge"), "-S", self.munge_socket, input=cred.stdout,
                            check=False, timeout=10)
            if back.returncode != 0:
                raise RuntimeError(back.stderr.strip())
            return True

        self.wait_for("munged to answer (munge -n | unmunge)", munge_works, 20, watch=("munged",))

    # -- mariadb
    def _start_mariadb(self):
        datadir = self.root / "mysql"
        if not (datadir / "mysql").exists():
            res = self.run(_which("mariadb-install-db"), "--no-defaults", f"--datadir={datadir}",
                           "--user=root", "--skip-test-db", "--auth-root-authentication-method=socket",
                           timeout=120, check=False)
            (self.logdir / "mariadb-install-db.log").write_text(res.stdout + res.stderr)
            if res.returncode != 0:
                self.fail("mariadb-install-db failed", res.stderr[-3000:])
        self._spawn("mariadbd", [
            _which("mariadbd"), "--no-defaults", f"--datadir={datadir}", "--user=root",
            f"--socket={self.db_socket}", f"--port={self.ports['mysql']}", "--bind-address=127.0.0.1",
            "--skip-name-resolve", f"--pid-file={self.rundir / 'mysqld.pid'}",
            f"--log-error={self.logdir / 'mariadb.err'}", f"--tmpdir={self.root / 'tmp'}",
            "--innodb-buffer-pool-size=128M", "--innodb-log-file-size=64M",
            "--innodb-lock-wait-timeout=900", "--innodb-flush-log-at-trx-commit=0",
            "--skip-log-bin", "--max-connections=50",
        ])

        def ping():
            r = self.run(_which("mariadb-admin"), f"--socket={self.db_socket}", "-uroot", "ping",
                         check=False, timeout=10)
            if r.returncode != 0:
                raise RuntimeError((r.stderr or r.stdout).strip())
            return True

        self.wait_for("MariaDB to answer mariadb-admin ping", ping, 90, watch=("mariadbd",))
        pw = self.db_password
        sql = (
            f"CREATE USER IF NOT EXISTS 'slurm'@'127.0.0.1' IDENTIFIED BY '{pw}';"
            f"CREATE USER IF NOT EXISTS 'slurm'@'localhost' IDENTIFIED BY '{pw}';"
            "GRANT ALL ON slurm_acct_db.* TO 'slurm'@'127.0.0.1';"
            "GRANT ALL ON slurm_acct_db.* TO 'slurm'@'localhost';"
            "FLUSH PRIVILEGES;"
        )
        self.run(_which("mariadb"), f"--socket={self.db_socket}", "-uroot", "-e", sql, timeout=30)

    # -- slurm configuration
    def _detect_node(self) -> tuple[int, int]:
        r = self.run(_which("slurmd"), "-C", check=False, timeout=20)
        cpus, mem = os.cpu_count() or 1, 2048
        for tok in r.stdout.split():
            k, _, v = tok.partition("=")
            if k == "CPUs" and v.isdigit():
                cpus = int(v)
            elif k == "RealMemory" and v.isdigit():
                mem = int(v)
        return cpus, mem

    def _write_slurm_conf(self):
        cpus, mem = self._detect_node()
        cpus = self.cpus or cpus
        mem = self.real_memory_mb or max(1024, min(mem - 512, 8192))
        self.node_cpus, self.node_memory = cpus, mem
        r = self.root
        auth = f"AuthInfo=socket={self.munge_socket}"
        conf = f"""\
        # Written by tests/slurm/slurmcluster.py -- a throw-away single-node test cluster.
        ClusterName={self.cluster_name}
        SlurmctldHost={self.node}(127.0.0.1)
        SlurmctldPort={self.ports['slurmctld']}
        SlurmdPort={self.ports['slurmd']}
        SlurmUser=root
        SlurmdUser=root
        AuthType=auth/munge
        CredType=cred/munge
        {auth}
        StateSaveLocation={r / 'state'}
        SlurmdSpoolDir={r / 'spool'}/%n
        SlurmctldPidFile={self.rundir / 'slurmctld.pid'}
        SlurmdPidFile={self.rundir / 'slurmd.pid'}
        SlurmctldLogFile={self.logdir / 'slurmctld.log'}
        SlurmdLogFile={self.logdir / 'slurmd.log'}
        SlurmctldDebug=info
        SlurmdDebug=info
        TmpFS={r / 'tmp'}
        # no systemd, no cgroups needed: track job processes through /proc
        ProctrackType=proctrack/linuxproc
        TaskPlugin=task/none
        JobAcctGatherType=jobacct_gather/linux
        JobAcctGatherFrequency=10
        JobContainerType=job_container/none
        MpiDefault=none
        SwitchType=switch/none
        SchedulerType=sched/backfill
        SelectType=select/cons_tres
        SelectTypeParameters=CR_Core_Memory
        AccountingStorageType=accounting_storage/slurmdbd
        AccountingStorageHost=127.0.0.1
        AccountingStoragePort={self.ports['slurmdbd']}
        # for connections to slurmdbd the munge socket is given here, not in AuthInfo
        AccountingStoragePass={self.munge_socket}
        AccountingStorageEnforce=associations,limits
        # keep the executor plugin's --comment (rule_<rule>_wildcards_<...>) in sacct
        AccountingStoreFlags=job_comment
        JobCompType=jobcomp/none
        ReturnToService=2
        MinJobAge=300
        KillWait=5
        InactiveLimit=0
        MessageTimeout=20
        SlurmctldTimeout=60
        SlurmdTimeout=120
        NodeName={self.node} NodeAddr=127.0.0.1 CPUs={cpus} RealMemory={mem} State=UNKNOWN
        PartitionName={self.partition} Nodes={self.node} Default=YES MaxTime=INFINITE State=UP
        """
        self.slurm_conf.write_text(textwrap.dedent(conf))
        (self.etc / "cgroup.conf").write_text(
            "# not used: proctrack/linuxproc and task/none need no cgroups\nCgroupPlugin=autodetect\n"
            "IgnoreSystemd=yes\n")
        dbd = f"""\
        # Written by tests/slurm/slurmcluster.py
        AuthType=auth/munge
        {auth}
        DbdHost={self.node}
        DbdAddr=127.0.0.1
        DbdPort={self.ports['slurmdbd']}
        SlurmUser=root
        LogFile={self.logdir / 'slurmdbd.log'}
        PidFile={self.rundir / 'slurmdbd.pid'}
        DebugLevel=info
        StorageType=accounting_storage/mysql
        StorageHost=127.0.0.1
        StoragePort={self.ports['mysql']}
        StorageUser=slurm
        StoragePass={self.db_password}
        StorageLoc=slurm_acct_db
        """
        p = self.etc / "slurmdbd.conf"
        p.write_text(textwrap.dedent(dbd))
        p.chmod(0o600)

    # -- slurmdbd + accounting
    def _start_slurmdbd(self):
        self._spawn("slurmdbd", [_which("slurmdbd"), "-D"])

        def answers():
            r = self.run(_which("sacctmgr"), "-n", "-P", "show", "cluster", check=False, timeout=20)
            if r.returncode != 0:
                _raise_for(r)
            return True

        self.wait_for("slurmdbd to answer `sacctmgr show cluster`", answers, 120,
                      watch=("slurmdbd", "mariadbd", "munged"))

    def _register_accounting(self):
        sam = _which("sacctmgr")
        self.run(sam, "-i", "add", "cluster", self.cluster_name, check=False)
        r = self.run(sam, "-n", "-P", "show", "cluster", "format=cluster")
        if self.cluster_name not in r.stdout.split():
            self.fail(f"cluster {self.cluster_name} not registered in slurmdbd", r.stdout + r.stderr)
        self.run(sam, "-i", "add", "account", self.account, f"Cluster={self.cluster_name}",
                 "Description=granular test account", "Organization=granular-ripples", check=False)
        user = pwd.getpwuid(os.getuid()).pw_name
        self.run(sam, "-i", "add", "user", user, f"Account={self.account}",
                 f"Cluster={self.cluster_name}", check=False)
        r = self.run(sam, "-n", "-P", "show", "assoc", f"user={user}", "format=account")
        if self.account not in r.stdout.split():
            self.fail(f"user {user} has no association with account {self.account}",
                      r.stdout + r.stderr)
        self.user = user

    # -- slurmctld / slurmd
    def _start_slurmctld(self):
        self._spawn("slurmctld", [_which("slurmctld"), "-D", "-i"])

        def up():
            r = self.run(_which("scontrol"), "ping", check=False, timeout=20)
            if "UP" not in r.stdout:
                _raise_for(r)
            return True

        self.wait_for("slurmctld to answer `scontrol ping`", up, 60,
                      watch=("slurmctld", "slurmdbd", "munged"))

    def node_state(self) -> str:
        r = self.run(_which("sinfo"), "-h", "-N", "-n", self.node, "-o", "%T", check=False, timeout=20)
        return r.stdout.strip()

    def _start_slurmd(self):
        self._spawn("slurmd", [_which("slurmd"), "-D", "-N", self.node])

        def idle():
            state = self.node_state()
            if state.startswith(("drain", "down", "fail")) and time.monotonic() - t0 > 20:
                detail = self.run(_which("scontrol"), "show", "node", self.node, check=False)
                self.fail(f"node {self.node} registered in state {state!r}", detail.stdout)
            if state.rstrip("*") in ("idle", "mixed", "allocated"):
                return True
            raise RuntimeError(f"node state {state!r}")

        t0 = time.monotonic()
        self.wait_for(f"slurmd on {self.node} to register and the node to become idle", idle, 60,
                      watch=("slurmd", "slurmctld"))

    # ------------------------------------------------------------------ jobs
    def queue(self) -> dict[str, dict]:
        """squeue: job id -> {state, reason, time} for every job still known to slurmctld."""
        r = self.run(_which("squeue"), "-h", "-o", "%i|%T|%r|%M|%j", check=False, timeout=20)
        out = {}
        for line in r.stdout.splitlines():
            parts = line.split("|")
            if len(parts) >= 4:
                out[parts[0]] = {"state": parts[1], "reason": parts[2], "time": parts[3]}
        return out

    SACCT_FIELDS = ("JobIDRaw", "JobName", "State", "Account", "Partition", "AllocCPUS", "NTasks",
                    "ExitCode", "Comment")

    def sacct(self, job_ids=None, name: str | None = None, steps: bool = False) -> list[dict]:
        """Accounting records (from slurmdbd) of the given jobs / job name, as dicts."""
        cmd = [_which("sacct"), "-a", "-P", "-n", "--format=" + ",".join(self.SACCT_FIELDS)]
        if not steps:
            cmd.append("-X")
        if job_ids:
            cmd.append("--jobs=" + ",".join(map(str, job_ids)))
        if name:
            cmd.append("--name=" + name)
        r = self.run(*cmd, timeout=30)
        rows = []
        for line in r.stdout.splitlines():
            parts = line.split("|", len(self.SACCT_FIELDS) - 1)
            if len(parts) == len(self.SACCT_FIELDS):
                rows.append(dict(zip(self.SACCT_FIELDS, parts)))
        return rows

    def explain_jobs(self) -> str:
        """squeue and `scontrol show job` of everything in the queue (for failure messages)."""
        r = self.run(_which("squeue"), "-o", "%.8i %.10T %.24r %.10M %.30j", check=False, timeout=20)
        text = f"squeue:\n{r.stdout}{r.stderr}"
        for jid in list(self.queue())[:5]:
            j = self.run(_which("scontrol"), "show", "job", jid, check=False, timeout=20)
            text += f"\nscontrol show job {jid}:\n{j.stdout}{j.stderr}"
        n = self.run(_which("scontrol"), "show", "node", self.node, check=False, timeout=20)
        return text + f"\nscontrol show node {self.node}:\n{n.stdout}{n.stderr}"

    def wait_accounted(self, job_ids, timeout: float = 60.0) -> dict[str, dict]:
        """Wait until sacct reports every job in a final state; return id -> record."""
        ids = [str(j) for j in job_ids]
        final = ("COMPLETED", "FAILED", "CANCELLED", "TIMEOUT", "OUT_OF_MEMORY", "NODE_FAIL",
                 "BOOT_FAIL", "DEADLINE", "PREEMPTED")

        def done():
            recs = {r["JobIDRaw"]: r for r in self.sacct(ids)}
            missing = [j for j in ids if j not in recs]
            if missing:
                raise RuntimeError(f"sacct has no record of jobs {missing} (slurmdbd not told?)")
            busy = {j: recs[j]["State"] for j in ids if not recs[j]["State"].split()[0] in final}
            if busy:
                raise RuntimeError(f"not finished according to sacct: {busy}")
            # slurmdbd may store a job's step records before the job's own record; until that
            # arrives the row has no partition and the placeholder name 'allocation'
            partial = [j for j in ids if not recs[j]["Partition"]]
            if partial:
                raise RuntimeError(f"sacct records of {partial} not complete yet (no partition)")
            return recs

        return self.wait_for(f"sacct to report jobs {', '.join(ids)} finished", done, timeout,
                             interval=1.0, watch=("slurmdbd", "slurmctld"))

    def wait_job(self, job_id, timeout: float = 120.0, max_pending: float = 60.0) -> dict:
        """Wait for one job to leave the queue, then for its sacct record; return the record.

        A job still PENDING after ``max_pending`` seconds fails with squeue's reason.
        """
        job_id = str(job_id)
        t0 = time.monotonic()
        while True:
            q = self.queue().get(job_id)
            if q is None:
                break
            waited = time.monotonic() - t0
            if q["state"] == "PENDING" and waited > max_pending:
                self.fail(f"job {job_id} still PENDING after {waited:.0f} s (reason: {q['reason']})",
                          self.explain_jobs())
            if waited > timeout:
                self.fail(f"job {job_id} not finished after {timeout:.0f} s (state {q['state']})",
                          self.explain_jobs())
            time.sleep(0.5)
        return self.wait_accounted([job_id], timeout=max(10.0, timeout - (time.monotonic() - t0)))[job_id]

    def cancel_all(self, timeout: float = 30.0) -> None:
        if not any(d.name == "slurmctld" and d.proc.poll() is None for d in self.daemons):
            return
        ping = self.run(_which("scontrol"), "ping", check=False, timeout=15)
        if "UP" not in ping.stdout:
            return
        self.run(_which("scancel"), "--full", f"--user={getattr(self, 'user', 'root')}", check=False)
        t0 = time.monotonic()
        while time.monotonic() - t0 < timeout:
            r = self.run(_which("squeue"), "-h", "-o", "%i", check=False, timeout=20)
            if r.returncode == 0 and not r.stdout.strip():
                return
            time.sleep(0.5)
        self.log(f"[slurm] jobs still in squeue after scancel ({timeout:.0f} s)")

    # ------------------------------------------------------------------ stop
    def stop(self, timeout: float = 20.0) -> None:
        """Stop the daemons this object started, newest first, by their process ids."""
        with contextlib.suppress(Exception):
            self.cancel_all()
        for d in reversed(self.daemons):
            if d.proc.poll() is not None:
                continue
            with contextlib.suppress(ProcessLookupError):
                d.proc.send_signal(signal.SIGTERM)
            try:
                d.proc.wait(timeout=timeout)
            except subprocess.TimeoutExpired:
                self.log(f"[slurm] {d.name} (pid {d.proc.pid}) ignored SIGTERM for {timeout:.0f} s; SIGKILL")
                with contextlib.suppress(ProcessLookupError):
                    d.proc.kill()
                d.proc.wait(timeout=10)
            self.log(f"[slurm] stopped {d.name} (pid {d.proc.pid}, rc {d.proc.returncode})")

    def __enter__(self):
        return self.start()

    def __exit__(self, *exc):
        self.stop()
        return False


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    sub = ap.add_subparsers(dest="cmd", required=True)
    s = sub.add_parser("start", help="start a cluster under DIR and keep it running until SIGINT/SIGTERM")
    s.add_argument("dir", type=Path)
    s.add_argument("--install", action="store_true", help="apt-get install the packages if missing")
    args = ap.parse_args(argv)
    if args.install:
        ensure_installed()
    elif missing_executables():
        print(f"missing: {', '.join(missing_executables())} (use --install)", file=sys.stderr)
        return 2
    cluster = SlurmCluster(args.dir)
    def _terminate(*_):
        raise KeyboardInterrupt  # unwinds start() or the wait loop; `finally` stops the daemons

    signal.signal(signal.SIGTERM, _terminate)
    try:
        cluster.start()
        (args.dir / "env.sh").write_text(f"export SLURM_CONF={cluster.slurm_conf}\n"
                                         f"export PATH={cluster.bindir}:$PATH:/usr/sbin\n")
        print(f"cluster up: source {args.dir / 'env.sh'}; account {cluster.account}, "
              f"partition {cluster.partition}", flush=True)
        while True:
            time.sleep(1)
    except KeyboardInterrupt:
        pass
    except ClusterError as exc:
        print(exc, file=sys.stderr)
        return 1
    finally:
        cluster.stop()
    return 0


if __name__ == "__main__":
    sys.exit(main())
