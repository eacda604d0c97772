"""Starting, watching and stopping the processes of a run, and the progress display.

Order: bus logger (canlog, until it has joined the bus), plant (until its first progress line,
so that it is on the bus before the firmware's NMT reset), firmware. Every wait is bounded:
 - the run as a whole (deadline_s of wall time): then the firmware gets SIGTERM (it stops with
   the drives disabled), the plant too, and whatever is still alive 3 s later gets SIGKILL;
 - after one of plant and firmware has exited, the other one gets grace_s[name] to reach its safe
   state and exit on its own (it is expected to: no SYNC / no command watchdogs), then the same
   SIGTERM / SIGKILL sequence; the runner reports that it had to stop it.
The processes run in sessions of their own, so a Ctrl-C on the terminal reaches only the runner,
which then asks the firmware to stop (SIGTERM) and waits as above; a second Ctrl-C kills all.
"""
import os
import signal
import subprocess
import sys
import threading
import time

KILL_AFTER_TERM_S = 3.0
PLANT_RT_PRIORITY = 70  # SCHED_FIFO priority of the plant in real time (the firmware takes 80)


class Child:
    def __init__(self, name, cmd, log_path, pipe_stdout=False):
        self.name = name
        self.cmd = cmd
        self.log = open(log_path, "ab")
        self.popen = subprocess.Popen(
            cmd, stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE if pipe_stdout else self.log, stderr=self.log,
            start_new_session=True)
        self.started = time.monotonic()
        self.ended = None
        self.rc = None
        self.stopped_by_runner = None  # why the runner signalled it, if it did
        self.term_sent = None          # monotonic time of the SIGTERM, if any
        self.cpu_s = None              # user + system CPU time, once it has ended

    @property
    def pid(self):
        return self.popen.pid

    def poll(self):
        if self.rc is None:
            # wait4 instead of Popen.poll: the same reaping, plus the child's CPU time
            try:
                pid, status, usage = os.wait4(self.popen.pid, os.WNOHANG)
            except ChildProcessError:  # reaped elsewhere: Popen knows the status
                pid, status, usage = 0, None, None
                if self.popen.poll() is not None:
                    self._ended(self.popen.returncode)
            if pid != 0:
                self.popen.returncode = os.waitstatus_to_exitcode(status)
                self.cpu_s = usage.ru_utime + usage.ru_stime
                self._ended(self.popen.returncode)
        return self.rc

    def _ended(self, rc):
        self.rc = rc
        self.ended = time.monotonic()
        self.log.close()

    def alive(self):
        return self.poll() is None

    def send(self, sig):
        if self.alive():
            try:
                os.kill(self.popen.pid, sig)
            except ProcessLookupError:
                pass

    def stop(self, why):
        """SIGTERM now, SIGKILL KILL_AFTER_TERM_S later (see kill_overdue)."""
        if not self.alive():
            return
        if self.stopped_by_runner is None:
            self.stopped_by_runner = why
        if self.term_sent is None:
            self.term_sent = time.monotonic()
            self.send(signal.SIGTERM)

    def kill_overdue(self):
        if self.term_sent is not None and self.alive() and \
                time.monotonic() - self.term_sent > KILL_AFTER_TERM_S:
            self.send(signal.SIGKILL)

    def exit_text(self):
        if self.rc is None:
            return "still running"
        if self.rc < 0:
            try:
                return "killed by %s" % signal.Signals(-self.rc).name
            except ValueError:
                return "killed by signal %d" % -self.rc
        return "exit status %d" % self.rc

    def info(self):
        return {
            "pid": self.popen.pid,
            "exit_status": self.rc if self.rc is not None and self.rc >= 0 else None,
            "signal": signal.Signals(-self.rc).name if self.rc is not None and self.rc < 0 else None,
            "wall_s": round((self.ended or time.monotonic()) - self.started, 3),
            "cpu_s": None if self.cpu_s is None else round(self.cpu_s, 3),
            "stopped_by_runner": self.stopped_by_runner,
        }


class Progress:
    """The plant's `progress <t_s> <duration_s>` lines, shown on a terminal as one line updated in
    place, otherwise as a plain line about every report_s seconds (and at the end)."""

    def __init__(self, label, duration_s, out=sys.stdout, report_s=1.0):
        self.label = label
        self.duration_s = duration_s
        self.out = out
        self.tty = out.isatty()
        self.report_s = report_s
        self.t = 0.0
        self.seen = threading.Event()
        self.lock = threading.Lock()
        self.stray = []  # other lines the plant printed on stdout (the contract says none)
        self.t0 = time.monotonic()
        self.last_draw = 0.0
        self.drawn = False

    def feed(self, line):
        parts = line.split()
        if len(parts) == 3 and parts[0] == "progress":
            try:
                t, d = float(parts[1]), float(parts[2])
            except ValueError:
                self.stray.append(line)
                return
            with self.lock:
                self.t = t
                if d > 0:
                    self.duration_s = d
            self.seen.set()
        elif line.strip():
            self.stray.append(line)

    def reader(self, stream):
        for raw in iter(stream.readline, b""):
            self.feed(raw.decode("utf-8", "replace").rstrip("\n"))
        stream.close()

    def text(self, width=24):
        with self.lock:
            t, d = self.t, self.duration_s
        frac = min(max(t / d, 0.0), 1.0) if d > 0 else 0.0
        wall = time.monotonic() - self.t0
        if not self.tty:
            return "%s: t %.2f / %.2f s (%3.0f %%), wall %.1f s" % (self.label, t, d, 100 * frac,
                                                                     wall)
        n = int(round(frac * width))
        return "%s  t %6.2f / %.2f s  [%s%s] %3.0f %%  wall %.1f s" % (
            self.label, t, d, "#" * n, "." * (width - n), 100 * frac, wall)

    def _write(self, text):
        if self.out is None:
            return
        try:
            self.out.write(text)
            self.out.flush()
        except OSError:  # e.g. a closed pipe: the run goes on, only the display stops
            self.out = None

    def tick(self, final=False):
        now = time.monotonic()
        if self.tty:
            if final or now - self.last_draw >= 0.1:
                self._write("\r" + self.text() + "\033[K")
                self.last_draw = now
                self.drawn = True
        elif final or now - self.last_draw >= self.report_s:
            if self.last_draw == 0.0 and not final:
                self.last_draw = now  # first plain line after report_s, not at once
                return
            self._write(self.text() + "\n")
            self.last_draw = now

    def finish(self):
        self.tick(final=True)
        if self.tty and self.drawn:
            self._write("\n")


class Outcome:
    def __init__(self):
        self.notes = []       # runner-level faults, first one first
        self.plant_priority = None  # what became of the plant's real-time priority
        self.children = {}    # name -> Child
        self.injected = None  # {"process", "at_s"} when a kill was injected
        self.wall_s = 0.0


class _Interrupt(Exception):
    pass


def _on_term(signum, frame):
    raise _Interrupt()


def set_fifo(pid, priority):
    """SCHED_FIFO for a running process; the outcome as text."""
    try:
        os.sched_setscheduler(pid, os.SCHED_FIFO, os.sched_param(priority))
        return "SCHED_FIFO %d" % priority
    except (OSError, AttributeError) as e:
        return "not permitted: %s" % (getattr(e, "strerror", None) or e)


def run(canlog_cmd, plant_cmd, firmware_cmd, out_dir, progress, deadline_s, grace_s,
        kill=None, kill_at_s=None, plant_priority=None):
    """Run the three processes; returns an Outcome. kill = "plant" | "firmware": fault injection,
    SIGKILL that process once the plant reports t >= kill_at_s. plant_priority: SCHED_FIFO
    priority for the plant (set right after it started, before it cycles)."""
    oc = Outcome()
    t_start = time.monotonic()
    ready = os.path.join(out_dir, ".canlog-ready")
    if os.path.exists(ready):
        os.unlink(ready)
    old_term = signal.signal(signal.SIGTERM, _on_term)
    children = oc.children
    reader = None
    try:
        try:
            canlog = Child("canlog", canlog_cmd, os.path.join(out_dir, "canlog.log"))
            children["canlog"] = canlog
            t_ready = time.monotonic() + 5.0
            while not os.path.exists(ready) and canlog.alive() and time.monotonic() < t_ready:
                time.sleep(0.01)
            if not os.path.exists(ready):
                oc.notes.append("bus logger did not start (%s): %s" % (
                    canlog.exit_text(), _tail(os.path.join(out_dir, "canlog.log"))))
                return oc

            plant = Child("plant", plant_cmd, os.path.join(out_dir, "plant.log"), pipe_stdout=True)
            children["plant"] = plant
            if plant_priority is not None:
                oc.plant_priority = set_fifo(plant.pid, plant_priority)
            reader = threading.Thread(target=progress.reader, args=(plant.popen.stdout,),
                                      daemon=True)
            reader.start()
            t_ready = time.monotonic() + 3.0
            while not progress.seen.is_set() and plant.alive() and time.monotonic() < t_ready:
                time.sleep(0.005)
            if not plant.alive():
                oc.notes.append("plant exited before the firmware started (%s): %s" % (
                    plant.exit_text(), _tail(os.path.join(out_dir, "plant.log"))))
                return oc

            firmware = Child("firmware", firmware_cmd, os.path.join(out_dir, "firmware.log"))
            children["firmware"] = firmware
            _watch(oc, plant, firmware, progress, t_start + deadline_s, grace_s, kill, kill_at_s)
        except _Interrupt:
            oc.notes.insert(0, "interrupted")
            _drain_after_interrupt(children)
    finally:
        # nothing the runner started outlives it
        for c in children.values():
            if c.name != "canlog":
                c.stop("runner exit")
        _wait_all([c for c in children.values() if c.name != "canlog"])
        if "canlog" in children:
            time.sleep(0.2)  # the last frames reach the logger
            children["canlog"].stop("end of run")
            _wait_all([children["canlog"]])
        if reader is not None:
            reader.join(timeout=2.0)
        progress.finish()
        signal.signal(signal.SIGTERM, old_term)
        oc.wall_s = time.monotonic() - t_start
    return oc


def _watch(oc, plant, firmware, progress, deadline, grace_s, kill, kill_at_s):
    pair = {"plant": plant, "firmware": firmware}
    other_deadline = None
    interrupted = False
    while True:
        try:
            time.sleep(0.02)
            progress.tick()
            now = time.monotonic()
            for c in pair.values():
                c.poll()
                c.kill_overdue()
            if kill is not None and oc.injected is None and kill_at_s is not None:
                with progress.lock:
                    t = progress.t
                if t >= kill_at_s and pair[kill].alive():
                    pair[kill].send(signal.SIGKILL)
                    oc.injected = {"process": kill, "at_s": round(t, 6)}
            alive = [c for c in pair.values() if c.alive()]
            if not alive:
                return
            if len(alive) == 1 and other_deadline is None:
                other_deadline = now + grace_s[alive[0].name]
            if other_deadline is not None and now > other_deadline and alive[0].term_sent is None:
                c = alive[0]
                c.stop("did not exit within %.1f s after the %s ended" % (
                    grace_s[c.name], "plant" if c is firmware else "firmware"))
                oc.notes.append("%s %s; the runner stopped it" % (c.name, c.stopped_by_runner))
            if now > deadline and any(c.term_sent is None for c in alive):
                oc.notes.append("run timeout: still running after the wall-clock limit; the runner "
                                "stopped %s" % " and ".join(c.name for c in alive))
                for c in (firmware, plant):
                    c.stop("run timeout")
        except (KeyboardInterrupt, _Interrupt):
            if interrupted:
                for c in pair.values():
                    c.send(signal.SIGKILL)
                oc.notes.insert(0, "interrupted twice: processes killed")
                return
            interrupted = True
            oc.notes.insert(0, "interrupted")
            firmware.stop("interrupted")  # the firmware disables the drives and stops them
            deadline = time.monotonic() + 10.0


def _drain_after_interrupt(children):
    for c in children.values():
        c.stop("interrupted")


def _wait_all(children):
    t_end = time.monotonic() + KILL_AFTER_TERM_S + 2.0
    while any(c.alive() for c in children):
        for c in children:
            c.kill_overdue()
        if time.monotonic() > t_end:
            for c in children:
                c.send(signal.SIGKILL)
        time.sleep(0.02)


def _tail(path, n=5):
    try:
        with open(path, errors="replace") as f:
            lines = [l.rstrip() for l in f if l.strip()]
        return " | ".join(lines[-n:]) or "(no output)"
    except OSError:
        return "(no log)"
