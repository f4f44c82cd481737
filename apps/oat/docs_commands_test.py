"""Runs the commands of README.md and docs/python.md as written (CTest: docs_commands_test).

    docs_commands_test.py SOURCE_DIR OAT PYTHONPATH

The standard says a test runs the documentation's commands as written: the blocks are read
from the files when the test runs, never copied into it, so a command that stops working
fails here.

Which blocks run is said by the fence's language:

- ```sh / ```bash: every command, in order, by `bash -e -o pipefail -c`, each in its own
  shell (one command a line; a trailing backslash continues it onto the next);
- ```python: the file's blocks, in order, in one interpreter session per file (later blocks
  use the names of earlier ones, as a reader typing them into one session would); a
  traceback names the Markdown file and its line;
- ```text, ```cpp, ```yaml, ```json: not commands (output, code excerpts, files), not run.
  A fence without a language, or with another, is an error: say what the block is.
- `<!-- not run: REASON -->` on the line before a fence skips that block; the reason is
  required and printed.

Commands the test cannot run are listed in NOT_RUN with the reason; each entry must still be
in its file, so the list cannot rot silently. Long studies run on the configurations of
SHORTENED, with fewer trials.

Both files run, README.md first, in one fresh temporary directory that stands in for a
checkout after `scripts/main.sh`: `configs/` and `examples/kalibr/` are copies of the
repository's, and
`build/release/python` and `build/release/apps/oat/oat` are the build under test; `oat` on
PATH is the build's program and PYTHONPATH the build's package. docs/python.md's last block
analyses the `out/paper` the README's commands wrote.
"""
import json
import os
import shlex
import shutil
import signal
import subprocess
import sys
import tempfile
import time

import yaml

FILES = ["README.md", "docs/python.md"]
RUN = {"sh", "bash", "python"}
NOT_COMMANDS = {"text", "cpp", "yaml", "json"}
NOT_RUN_MARK = "<!-- not run:"
TIMEOUT_S = 300  # a hung command fails the test instead of CTest's timeout

#: (file, command) -> why the test does not run it. The command is compared word by word,
#: without its comment.
NOT_RUN = {
    ("README.md", "bash scripts/main.sh"):
        "installs Debian packages as root and builds build/release; CI runs it (.ci/run)",
    ("README.md", "bash scripts/test.sh"):
        "installs packages, builds every configuration and runs every test, this one too; "
        "CI runs it (.ci/run)",
    ("docs/python.md", "cmake --install build/release"):
        "writes to /usr/local as root and needs build/release; scripts/test.sh installs into "
        "build/ci-install and imports the installed package from there alone",
    ("docs/python.md", '/usr/bin/python3 -c "import oat"'):
        "tests the install above, which is not run; with the test's PYTHONPATH it would "
        "import the build tree's package and prove nothing (scripts/test.sh does it)",
}

#: configs/FILE -> the trials the test's copy runs, and why: the documented studies take
#: 40 s (paper.yaml, six trials) and 21 minutes (study.yaml, 100) on two cores. With one
#: trial every method, landmark level, shard, merge, figure and statistic still runs.
SHORTENED = {
    "paper.yaml": (1, "six trials take 40 s on two cores, and the README runs this study, a "
                      "shard of it and a merge, and resumes it from Python"),
    "study.yaml": (1, "100 trials take 21 minutes on two cores; one, its statistics and "
                      "figures take half of this test's time"),
}

#: The Python session: reads {"path", "line", "code"} a line from stdin, runs the code in
#: one namespace and answers on the status pipe {"ok": true} or, after printing the
#: traceback, the line of the file that raised (stdout and stderr are the blocks').
DRIVER = r"""
import json, os, sys, traceback
status = os.fdopen(int(sys.argv[1]), "w")
namespace = {"__name__": "__main__"}
for request in sys.stdin:
    block = json.loads(request)
    answer = {"ok": True}
    try:
        # Padded so that line numbers, and the source lines tracebacks show, are the file's.
        code = compile("\n" * (block["line"] - 1) + block["code"], block["path"], "exec")
        exec(code, namespace)
    except BaseException as e:
        traceback.print_exception(type(e), e, e.__traceback__.tb_next)  # not this loop's frame
        frames = [f for f in traceback.extract_tb(e.__traceback__) if f.filename == block["path"]]
        # The block's own statement that raised: the outermost frame in the file.
        line = frames[0].lineno if frames else getattr(e, "lineno", None) or block["line"]
        answer = {"ok": False, "line": line, "error": traceback.format_exception_only(e)[-1]}
    sys.stdout.flush()
    sys.stderr.flush()
    print(json.dumps(answer), file=status, flush=True)
"""


def blocks(path, rel):
    """The fenced blocks of a Markdown file: (language, first line of code, lines, reason)."""
    lines = open(path, encoding="utf-8").read().split("\n")
    out, i = [], 0
    while i < len(lines):
        if not lines[i].lstrip().startswith("```"):
            i += 1
            continue
        indent = len(lines[i]) - len(lines[i].lstrip())  # a fence inside a list item
        language = lines[i].strip()[3:].strip()
        reason = None
        if i > 0 and lines[i - 1].strip().startswith(NOT_RUN_MARK):
            reason = lines[i - 1].strip()[len(NOT_RUN_MARK):].removesuffix("-->").strip()
            if not reason:
                sys.exit(f"{rel}:{i}: '{NOT_RUN_MARK} -->' needs a reason")
        end = i + 1
        while end < len(lines) and not lines[end].lstrip().startswith("```"):
            end += 1
        if end == len(lines):
            sys.exit(f"{rel}:{i + 1}: the fence is never closed")
        if language not in RUN | NOT_COMMANDS:
            sys.exit(f"{rel}:{i + 1}: fence language '{language}': use one of "
                     f"{sorted(RUN | NOT_COMMANDS)}, or mark the block '{NOT_RUN_MARK} ... -->'")
        out.append((language, i + 2, [line[indent:] for line in lines[i + 1:end]], reason))
        i = end + 1
    return out


def commands(first_line, lines):
    """A shell block's commands: (line, text), continuation lines joined, comments skipped."""
    out, pending, start = [], "", None
    for number, line in enumerate(lines, first_line):
        if not pending and (not line.strip() or line.lstrip().startswith("#")):
            continue
        if start is None:
            start = number
        if line.endswith("\\"):
            pending += line[:-1]
            continue
        out.append((start, (pending + line).strip()))
        pending, start = "", None
    return out


def words(command):
    """A command's words without its comment: how NOT_RUN entries are matched."""
    try:
        return shlex.split(command, comments=True)
    except ValueError:  # unbalanced quotes: bash will say so when it runs
        return [command]


def prepare(source_dir, oat, package, work):
    """The working directory: the checkout's paths the docs name, on the build under test."""
    shutil.copytree(os.path.join(source_dir, "configs"), os.path.join(work, "configs"))
    shutil.copytree(os.path.join(source_dir, "examples", "kalibr"),
                    os.path.join(work, "examples", "kalibr"))
    for name, (trials, _) in SHORTENED.items():
        config = os.path.join(work, "configs", name)
        text = open(config).read()
        documented = yaml.safe_load(text).get("experiment", {}).get("trials")
        line = f"  trials: {documented}"
        if documented is None or text.count(line + "\n") != 1:
            sys.exit(f"SHORTENED: configs/{name} has no line '{line}' under experiment:")
        open(config, "w").write(text.replace(line + "\n", f"  trials: {trials}\n"))
        assert yaml.safe_load(open(config))["experiment"]["trials"] == trials
    release = os.path.join(work, "build", "release")
    os.makedirs(os.path.join(release, "apps", "oat"))
    os.symlink(package, os.path.join(release, "python"))
    os.symlink(oat, os.path.join(release, "apps", "oat", "oat"))
    env = dict(os.environ)
    env["PATH"] = os.path.dirname(oat) + os.pathsep + env.get("PATH", "/usr/bin:/bin")
    env["PYTHONPATH"] = package
    env["MPLBACKEND"] = "Agg"
    return env


def run_shell(command, work, env):
    """Runs one command; returns (its exit status, negative for a signal; its output)."""
    process = subprocess.Popen(["bash", "-e", "-o", "pipefail", "-c", command], cwd=work,
                               env=env, text=True, stdin=subprocess.DEVNULL,
                               stdout=subprocess.PIPE, stderr=subprocess.STDOUT,
                               start_new_session=True)
    try:
        output, _ = process.communicate(timeout=TIMEOUT_S)
        return process.returncode, output
    except subprocess.TimeoutExpired:
        os.killpg(process.pid, signal.SIGKILL)  # the command's own children too
        output, _ = process.communicate()
        return -signal.SIGKILL, output + f"(timed out after {TIMEOUT_S} s)\n"


class PythonSession:
    """One interpreter for a file's python blocks."""

    def __init__(self, env, work):
        read, write = os.pipe()
        self.process = subprocess.Popen([sys.executable, "-u", "-c", DRIVER, str(write)],
                                        stdin=subprocess.PIPE, stderr=subprocess.STDOUT,
                                        text=True, env=env, cwd=work, pass_fds=[write])
        os.close(write)
        self.status = os.fdopen(read)

    def run(self, path, line, code):
        """Runs a block: {"ok": True}, or the line that raised and the error."""
        died = {"ok": False, "line": line, "error": "the Python session died\n"}
        try:
            self.process.stdin.write(json.dumps({"path": path, "line": line, "code": code}) + "\n")
            self.process.stdin.flush()
        except BrokenPipeError:
            return died
        answer = self.status.readline()
        return json.loads(answer) if answer else died

    def close(self):
        try:
            self.process.stdin.close()
        except BrokenPipeError:
            pass
        self.process.wait()


def run_file(rel, path, work, env, unused, failures):
    """Runs a Markdown file's blocks in order; appends each failure's place and command."""
    session = None
    for language, first, lines, reason in blocks(path, rel):
        if reason is not None:
            print(f"--- {rel}:{first - 1}: block not run: {reason}")
        elif language == "python":
            where = f"{rel}:{first}"
            print(f"=== {where}: python block")
            session = session or PythonSession(env, work)
            t = time.monotonic()
            answer = session.run(path, first, "\n".join(lines))
            print(f"    ({time.monotonic() - t:.1f} s)")
            if not answer["ok"]:
                index = answer["line"] - first
                source = lines[index].strip() if 0 <= index < len(lines) else ""
                at = f"{rel}:{answer['line']}: {source}"
                print(f"FAIL {at}: {answer['error']}", end="")
                failures.append(f"{at}  (python block of line {first}: {answer['error'].strip()})")
        elif language in RUN:
            for line, command in commands(first, lines):
                run_command(f"{rel}:{line}", rel, command, work, env, unused, failures)
    if session:
        session.close()


def run_command(where, rel, command, work, env, unused, failures):
    key = next((k for k in NOT_RUN if k[0] == rel and words(k[1]) == words(command)), None)
    if key:
        print(f"--- {where}: not run: {command}\n    {NOT_RUN[key]}")
        unused.pop(key, None)
        return
    t = time.monotonic()
    code, output = run_shell(command, work, env)
    print(f"=== {where}: {command}  ({time.monotonic() - t:.1f} s)")
    if code != 0:  # the output only of a command that failed
        status = f"killed by signal {-code}" if code < 0 else f"exit {code}"
        print(output, end="")
        print(f"FAIL {where}: {status}")
        failures.append(f"{where}: {command}  ({status})")


def main(argv):
    source_dir, oat, package = (os.path.abspath(a) for a in argv[1:4])
    sys.stdout.reconfigure(line_buffering=True)  # in order with the commands' own output
    for name, (trials, reason) in SHORTENED.items():
        print(f"shortened: configs/{name} runs with {trials} trial(s): {reason}")
    unused = dict(NOT_RUN)
    failures = []
    start = time.monotonic()
    with tempfile.TemporaryDirectory() as work:
        env = prepare(source_dir, oat, package, work)
        for rel in FILES:
            run_file(rel, os.path.join(source_dir, rel), work, env, unused, failures)
    for rel, command in unused:
        failures.append(f"{rel}: NOT_RUN lists '{command}', which the file no longer has")
    print(f"docs commands: {time.monotonic() - start:.0f} s")
    if failures:
        print("FAILED:\n  " + "\n  ".join(failures))
        sys.exit(1)


if __name__ == "__main__":
    main(sys.argv)
