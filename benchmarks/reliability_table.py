"""The reliability table: bad inputs, interruptions, concurrent runs, resuming, rerun
against this checkout; prints a Markdown table (row | command | exit status | last line).

    .venv/bin/python benchmarks/reliability_table.py

Works in temporary folders (about 5 minutes on 2 cores). The first table's rows are the first review of bad
inputs and interruptions, the second's the review of the newer parts (signed resume points, a Ray
address that does not answer, pool workers and a killed driver, report, sweep, goal envs); each is
also a test under tests/. Ctrl-C is sent from Python to a new session's process
group, as a terminal does, with SIGINT at its default in the commands even when this script runs in
the background (a shell's background jobs ignore SIGINT).
"""
import json, os, shutil, signal, subprocess, sys, tempfile, time
from pathlib import Path
REPO = Path(__file__).resolve().parents[1]
W = Path(tempfile.mkdtemp(prefix="reliability-")); os.chdir(W)
ENV = {**os.environ, "PYTHONPATH": str(REPO / "src"), "SDL_VIDEODRIVER": "dummy"}
PY = sys.executable
NP = [PY, "-m", "novelty_pursuit.cli"]
def last(s): return (s.strip().splitlines() or [""])[-1]
# Ctrl-C's SIGINT at its default in the commands, as in a terminal's foreground job (a background
# job, such as this script started with &, ignores it, and its children would inherit that)
def DEFAULT_SIGINT(): signal.signal(signal.SIGINT, signal.SIG_DFL)
def row(n, *args, cwd=None, show=None):
    p = subprocess.run([*NP, *args], capture_output=True, text=True, env=ENV, cwd=cwd)
    print(f"| {n} | `{show or 'novelty-pursuit ' + ' '.join(args)}` | {p.returncode} | {last(p.stderr) or last(p.stdout)} |", flush=True)
    return p
def quiet(*args): subprocess.run([*NP, *args], capture_output=True, env=ENV, check=True)
Path("corr.txt").write_text("#####\n#S.G#\n#####\n")
T = ["--steps", "2000", "--no-progress"]
print("| row | command | exit | last line |\n|---|---|---|---|")
row(1, "explore", "--seed", "-1", *T)
row(1, "train", "--seed", "-1", *T, "--out", "t1"); print(f"|  | (t1 exists afterwards: {Path('t1').exists()}) | | |")
row(1, "evaluate", "--checkpoint", "x.pt", "--seed", "-1")
row(2, "explore", "--seed", "99999999999999999999999", *T)
row(3, "train", "--hyperparams", "learning_rate=inf", *T, "--out", "t3")
for opt in ("--entropy-coef nan", "--rnd-learning-rate inf", "--bonus-coef inf", "--temperature inf"):
    row(4, "explore", *opt.split(), *T)
row(5, "explore", "--steps", "99999999999999999999999", "--no-progress")
quiet("train", "--env", "maze:corr.txt", "--steps", "400", "--eval-interval", "200", "--no-progress", "--out", "run")
row(6, "plot", "run", "--out", "/proc/x.png")
Path("mine").mkdir(); Path("mine/table1.csv").write_text("mine\n"); Path("mine/figure7.png").write_text("png")
row(7, "reproduce", "table1", "--out", "mine", "--seeds", "1", "--steps", "400", "--methods", "random", "--no-progress")
print(f"|  | (mine/ afterwards: {sorted(p.name for p in Path('mine').iterdir())}, table1.csv says {Path('mine/table1.csv').read_text().strip()!r}) | | |")
quiet("reproduce", "table1", "--env", "maze:corr.txt", "--out", "r8", "--seeds", "1", "--steps", "2000", "--methods", "random", "--no-progress")
row(8, "reproduce", "table1", "--env", "maze:corr.txt", "--out", "r8", "--seeds", "1", "--steps", "3000", "--methods", "random", "--no-progress")
# 9: Ctrl-C (SIGINT to the process group) during a reproduction
p = subprocess.Popen([*NP, "reproduce", "table1", "--out", "r9", "--seeds", "4", "--methods", "novelty-pursuit", "--steps", "200000",
                      "--workers", "1", "--no-progress"], stderr=subprocess.PIPE, text=True, env=ENV, start_new_session=True,
                     preexec_fn=DEFAULT_SIGINT)
time.sleep(15); os.killpg(p.pid, signal.SIGINT); t = time.time(); _, err = p.communicate(timeout=120)
print(f"| 9 | `novelty-pursuit reproduce table1 --out r9 --seeds 4 --methods novelty-pursuit --steps 200000 --workers 1`, SIGINT to the group after 15 s | {p.returncode} | {last(err)} (exit {time.time() - t:.1f} s after the signal; result.json files: {len(list(Path('r9').glob('runs/*/seed-*/result.json')))}; run folders started: {len(list(Path('r9').glob('runs/*/seed-*')))}) |")
# 10: Ctrl-C during train
p = subprocess.Popen([*NP, "train", "--env", "maze:corr.txt", "--method", "novelty-pursuit", "--steps", "20000", "--checkpoint-interval", "2000",
                      "--no-progress", "--out", "t10"], stderr=subprocess.PIPE, text=True, env=ENV, start_new_session=True,
                     preexec_fn=DEFAULT_SIGINT)
while not Path("t10/checkpoints/resume.pt").exists(): time.sleep(0.2)
time.sleep(1); os.killpg(p.pid, signal.SIGINT); _, err = p.communicate(timeout=120)
print(f"| 10 | `novelty-pursuit train --env maze:corr.txt --method novelty-pursuit --steps 20000 --checkpoint-interval 2000 --out t10`, SIGINT after its first checkpoint | {p.returncode} | {last(err)} (checkpoints: {sorted(x.name for x in Path('t10/checkpoints').iterdir())}) |")
row(10, "evaluate", "--checkpoint", "t10/checkpoints/final.pt")
p = row(10, "train", "--resume", "--out", "t10", "--no-progress")
print(f"|  | (after --resume: {sorted(x.name for x in Path('t10/checkpoints').iterdir())[-2:]}) | | |")
# 11: two trains into one folder at once
a = subprocess.Popen([*NP, "train", "--env", "maze:corr.txt", "--steps", "20000", "--seed", "0", "--no-progress", "--out", "t11"],
                     stderr=subprocess.PIPE, stdout=subprocess.DEVNULL, text=True, env=ENV)
while not Path("t11/.lock").exists(): time.sleep(0.1)
b = row(11, "train", "--env", "maze:corr.txt", "--steps", "20000", "--seed", "1", "--no-progress", "--out", "t11")
a.wait()
print(f"|  | (first run exit {a.returncode}; config.json seed {json.loads(Path('t11/config.json').read_text())['seed']}; TensorBoard files {len(list(Path('t11/tensorboard').iterdir()))}) | | |")
code = "import gymnasium as gym, novelty_pursuit; e = gym.make('NoveltyPursuit/Maze-v0', layout='corr.txt'); e.reset(seed=0); print('max_steps', e.unwrapped.max_steps)"
p = subprocess.run([PY, "-c", code], capture_output=True, text=True, env=ENV)
print(f"| 12 | `gym.make('NoveltyPursuit/Maze-v0', layout='corr.txt')` | {p.returncode} | {last(p.stdout)} {last(p.stderr)} |")
e1 = row(13, "evaluate", "--checkpoint", "run/checkpoints/final.pt", "--episodes", "5")
Path("corr.txt").write_text("#########\n#S.....G#\n#########\n"); Path("elsewhere").mkdir()
e2 = row(13, "evaluate", "--checkpoint", "../run/checkpoints/final.pt", "--episodes", "5", cwd="elsewhere",
         show="(layout file changed; from another folder) novelty-pursuit evaluate --checkpoint ../run/checkpoints/final.pt --episodes 5")
Path("corr.txt").write_text("#####\n#S.G#\n#####\n")
Path("run/checkpoints/my_model.pt").write_text("mine")
row(14, "train", "--env", "maze:corr.txt", "--steps", "400", "--no-progress", "--out", "run", "--force")
print(f"|  | (checkpoints/ afterwards: {sorted(x.name for x in Path('run/checkpoints').iterdir())}) | | |")
row(15, "evaluate", "--checkpoint", "t11")
Path("bare").mkdir(); shutil.copy("run/metrics.csv", "bare/metrics.csv")
row(15, "plot", "bare", "--out", "b.png")
p = subprocess.run([*NP, "plot", "run", "run", "--out", "c.png"], capture_output=True, text=True, env=ENV)
print(f"| 15 | `novelty-pursuit plot run run --out c.png` | {p.returncode} | {p.stdout.splitlines()[0]} |")
print(f"| 15 | eval rows of metrics.csv | | `{next(l for l in Path('run/metrics.csv').read_text().splitlines() if ',eval,' in l)}` |")
shutil.rmtree(W, ignore_errors=True)

# --- the rows of the newer parts' review (resume points, Ray, pool workers, report, sweep, goal envs) ---
W2 = Path(tempfile.mkdtemp(prefix="reliability-2-")); os.chdir(W2)
ENV["NOVELTY_PURSUIT_KEY"] = str(W2 / "key")  # a key of this table's own, not the user's
Path("corr.txt").write_text("#####\n#S.G#\n#####\n")
print("\n| row | command | exit | last line |\n|---|---|---|---|")
quiet("train", "--env", "maze:corr.txt", "--steps", "800", "--checkpoint-interval", "400", "--eval-interval", "400",
      "--no-progress", "--out", "r1")
Path("r1/checkpoints/final.pt").unlink()
import pickle
class Payload:
    def __reduce__(self): return (os.system, (f"touch {W2 / 'payload-ran'}",))
magic = b"novelty-pursuit resume state, pickle 5 with out-of-band buffers\n"
head = pickle.dumps({"state": Payload()}, protocol=5)
import struct
Path("r1/checkpoints/resume.pt").write_bytes(magic + struct.pack("<Q", len(head)) + head + struct.pack("<Q", 0))
row(1, "train", "--resume", "--out", "r1", show="(resume.pt swapped for a pickle that runs `touch`) novelty-pursuit train --resume --out r1")
print(f"|  | (the payload ran: {(W2 / 'payload-ran').exists()}) | | |")
import socket
with socket.socket() as s_:
    s_.bind(("127.0.0.1", 0)); port = s_.getsockname()[1]
t = time.time()
row(2, "reproduce", "table1", "--env", "maze:corr.txt", "--seeds", "1", "--steps", "320", "--methods", "random", "--backend",
    "ray", "--address", f"127.0.0.1:{port}", "--out", "r2")
print(f"|  | ({time.time() - t:.1f} s; r2 written: {Path('r2').exists()}) | | |")
p = subprocess.Popen([*NP, "reproduce", "table1", "--env", "maze:corr.txt", "--seeds", "2", "--methods", "novelty-pursuit",
                      "--steps", "200000", "--workers", "2", "--no-progress", "--out", "r3"], stdout=subprocess.DEVNULL,
                     stderr=subprocess.DEVNULL, env=ENV, start_new_session=True)
while len(list(Path("r3").glob("runs/*/seed-*/.lock"))) < 2: time.sleep(0.2)
pids = [json.loads(x.read_text())["pid"] for x in Path("r3").glob("runs/*/seed-*/.lock")]
os.kill(p.pid, signal.SIGKILL); p.wait(); time.sleep(3)
alive = [q for q in pids if Path(f"/proc/{q}").exists() and open(f"/proc/{q}/stat").read().split(")")[-1].split()[0] != "Z"]
print(f"| 3 | `novelty-pursuit reproduce table1 ... --workers 2 --out r3`, SIGKILL to the driver | -9 | workers {pids}, alive 3 s later: {alive} |")
quiet("reproduce", "table1", "--env", "maze:corr.txt", "--seeds", "1", "--steps", "320", "--methods", "random", "--no-progress", "--out", "r4")
quiet("report", "r4", "--out", "rep")
Path("rep/images/01-mine.png").write_bytes(b"\x89PNG\r\n\x1a\nmine")
row(4, "report", "r4", "--out", "rep", "--force")
print(f"|  | (rep/images/01-mine.png afterwards: {Path('rep/images/01-mine.png').exists()}) | | |")
Path("secret.txt").write_text("secret"); os.remove("r4/figure7.png"); os.symlink(W2 / "secret.txt", "r4/figure7.png")
row(5, "report", "r4", "--out", "rep5")
print(f"|  | (the secret in the page: {'secret' in Path('rep5/report.html').read_text()}) | | |")
for size in ("1e9", "1e-6", "1e-3"):
    row(6, "explore", "--env", "gym:FetchReach-v4", "--bin-size", size, "--steps", "200", "--no-progress")
for name in ("a\\u0000b", "x" * 300, "a|b"):
    Path("s.json").write_text('{"variants": {"' + name + '": {}}}')
    row(7, "sweep", "s.json", "--out", "s7", show=f"(variant {name[:12]!r}...) novelty-pursuit sweep s.json --out s7")
Path("s.json").write_text('{"variants": {"x": {"env": ["empty-room"]}}}'); row(7, "sweep", "s.json", "--out", "s7", show='(env ["empty-room"]) novelty-pursuit sweep s.json --out s7')
Path("s.json").write_text('{"variants": {"x": {}, "x": {"seed": 1}}}'); row(7, "sweep", "s.json", "--out", "s7", show="(a name twice) novelty-pursuit sweep s.json --out s7")
print(f"|  | (s7 written: {Path('s7').exists()}) | | |")
Path("s.json").write_text(json.dumps({"seeds": 1000, "variants": {str(i): {} for i in range(1000)}}))
t = time.time(); row(8, "sweep", "s.json", "--out", "s8", show="(10^6 runs) novelty-pursuit sweep s.json --out s8")
print(f"|  | ({time.time() - t:.1f} s) | | |")
row(9, "explore", "--env", "gym:nosuchmod:Foo-v0", "--steps", "100")
Path("r10").mkdir(); Path("r10/runs").mkdir(); Path("r10/reproduction.json").write_text("[1, 2]"); shutil.copy("r4/table1.json", "r10/")
row(10, "report", "r10", "--out", "rep10")
row(13, "reproduce", "table1", "--env", "gym:FetchReach-v4", "--seeds", "1")
p = subprocess.Popen([*NP, "train", "--env", "maze:corr.txt", "--method", "novelty-pursuit", "--steps", "200000", "--checkpoint-interval", "480",
                      "--vector-env", "subprocess", "--no-progress", "--out", "t14"], stderr=subprocess.PIPE, text=True, env=ENV,
                     start_new_session=True, preexec_fn=DEFAULT_SIGINT)
while not Path("t14/checkpoints/resume.pt").exists(): time.sleep(0.2)
os.killpg(p.pid, signal.SIGINT); _, err = p.communicate(timeout=120)
print(f"| 14 | `novelty-pursuit train ... --vector-env subprocess --out t14`, SIGINT to the group | {p.returncode} | {last(err)} ({len(err.strip().splitlines())} line(s) on stderr) |")
row(15, "explore", "--env", "maze:corr.txt", "--bin-size", "0.05", "--steps", "100")
row(16, "train", "--env", "maze:corr.txt", "--steps", "20", "--max-episode-steps", "100", "--eval-episodes", "1", "--final-eval-episodes", "1", "--no-progress", "--out", "t16")
quiet("train", "--env", "gym:FetchReach-v4", "--steps", "400", "--hyperparams", "n_batches=2", "--no-progress", "--out", "her")
row(12, "train", "--resume", "--out", "her")
row(17, "plot", "her", "--out", "her.png")
code = "import gymnasium as gym, novelty_pursuit; gym.make('NoveltyPursuit/Maze-v0', layout='corr.txt', max_steps={})"
for n in (0, -5):
    p = subprocess.run([PY, "-c", code.format(n)], capture_output=True, text=True, env=ENV)
    print(f"| 19 | `gym.make('NoveltyPursuit/Maze-v0', layout='corr.txt', max_steps={n})` | {p.returncode} | {last(p.stderr)} |")
Path("bom.txt").write_text("\ufeff#####\n#S.G#\n#####\n", encoding="utf-8")
row(22, "explore", "--env", "maze:bom.txt", "--method", "random", "--steps", "100", "--no-progress")
quiet("reproduce", "table1", "--env", "maze:corr.txt", "--seeds", "1", "--steps", "320", "--methods", "random", "--no-progress", "--out", "r23")
(Path("r23/runs/random/seed-0/result.json")).unlink()
quiet("train", "--env", "maze:corr.txt", "--steps", "160", "--no-progress", "--force", "--out", "r23/runs/random/seed-0")
row(23, "reproduce", "table1", "--env", "maze:corr.txt", "--seeds", "1", "--steps", "320", "--methods", "random", "--no-progress", "--out", "r23")
p = subprocess.run([*NP, "explore", "--env", "gym:PointMaze_UMaze-v3", "--steps", "1000", "--no-progress"], capture_output=True, text=True, env=ENV)
print(f"| 26 | `novelty-pursuit explore --env gym:PointMaze_UMaze-v3 --steps 1000` | {p.returncode} | {last(p.stderr)} |")
os.chdir("/"); shutil.rmtree(W2, ignore_errors=True)
# The third review's rows (no file names a module to import, completion records, report's files,
# resumes, the run lock)
W3 = Path(tempfile.mkdtemp(prefix="reliability-3-")); os.chdir(W3)
print("\n| row | command | exit | last line |\n|---|---|---|---|")
Path("download").mkdir(); Path("download/payload.py").write_text("open('PAYLOAD-RAN', 'w').write('x')\n")
quiet("train", "--env", "minigrid:MiniGrid-Empty-5x5-v0", "--steps", "400", "--checkpoint-interval", "200", "--no-progress", "--out", "m")
code = ("import torch; s = torch.load('m/checkpoints/final.pt', weights_only=True); "
        "s['config']['env'] = 'minigrid:download.payload:MiniGrid-Empty-5x5-v0'; torch.save(s, 'crafted.pt')")
subprocess.run([PY, "-c", code], env=ENV, check=True)
row(1, "evaluate", "--checkpoint", "crafted.pt", "--episodes", "1")
print(f"|  | (the payload ran: {Path('PAYLOAD-RAN').exists()}) | | |")
shutil.copytree("m", "m2"); os.remove("m2/checkpoints/final.pt")
c = json.loads(Path("m2/config.json").read_text()); c["env"] = "minigrid:download.payload:MiniGrid-Empty-5x5-v0"
Path("m2/config.json").write_text(json.dumps(c))
row(1, "train", "--resume", "--out", "m2", show="(config.json's env: minigrid:download.payload:...) novelty-pursuit train --resume --out m2")
Path("s.json").write_text(json.dumps({"base": {"env": "gym:download.payload:FetchReach-v4"}}))
row(1, "sweep", "s.json", "--out", "s1", show="(a sweep file's env: gym:download.payload:FetchReach-v4) novelty-pursuit sweep s.json --out s1")
print(f"|  | (the payload ran: {Path('PAYLOAD-RAN').exists()}) | | |")
# 2: a finished run's visits.csv cut short afterwards: the run is no finished run, and runs again
Path("corr.txt").write_text("#####\n#S.G#\n#####\n")
G = ["table1", "--env", "maze:corr.txt", "--seeds", "1", "--steps", "320", "--methods", "random", "--no-progress"]
quiet("reproduce", *G, "--out", "g2")
v = Path("g2/runs/random/seed-0/visits.csv"); v.write_text(v.read_text()[:10])
row(2, "reproduce", *G, "--out", "g2", show="(a run's visits.csv cut to 10 bytes) novelty-pursuit reproduce table1 ... --out g2")
print(f"|  | (visits.csv afterwards: {v.stat().st_size} bytes, its run's record holds: {Path('g2/runs/random/seed-0/complete.json').exists()}) | | |")
# 3: report over a folder whose CSV is a link to a file outside it
Path("secret.txt").write_text("x,y,visits\nSECRET,1,1\n"); os.remove("g2/figure7.csv"); os.symlink(W3 / "secret.txt", "g2/figure7.csv")
row(3, "report", "g2", "--out", "rep3", show="(g2/figure7.csv a link to secret.txt) novelty-pursuit report g2 --out rep3")
print(f"|  | (the secret in the page: {any('SECRET' in p.read_text() for p in Path('rep3').glob('report.*')) if Path('rep3').exists() else False}) | | |")
# 4: a run stopped between its final.pt and its summary
STOP = ("import sys, novelty_pursuit.run.driver as d\n"
        "def stop(path, data): raise KeyboardInterrupt\n"
        "d.write_json = stop\n"
        "from novelty_pursuit.cli import main; sys.exit(main(sys.argv[1:]))")
T4 = ["train", "--env", "maze:corr.txt", "--steps", "400", "--checkpoint-interval", "200", "--no-progress", "--out", "t4"]
p = subprocess.run([PY, "-c", STOP, *T4], capture_output=True, text=True, env=ENV)
print(f"| 4 | `novelty-pursuit {' '.join(T4)}`, stopped as it writes summary.json | {p.returncode} | {last(p.stderr)} |")
row(4, "train", "--resume", "--out", "t4", "--no-progress")
# 6: reproduce --force into a folder that a running train holds
p = subprocess.Popen([*NP, "train", "--env", "maze:corr.txt", "--steps", "200000", "--no-progress", "--out", "t6"],
                     stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL, env=ENV, start_new_session=True)
while not Path("t6/.lock").exists(): time.sleep(0.1)
before = sorted(x.name for x in Path("t6").iterdir())
row(6, "reproduce", *G, "--out", "t6", "--force")
print(f"|  | (t6 before: {before}; after: {sorted(x.name for x in Path('t6').iterdir())}) | | |")
os.killpg(p.pid, signal.SIGKILL); p.wait()
# 7: the cases that must be one line
for kwargs in ('{"max_episode_steps": 0}', '{"max_episode_steps": -5}', '{"max_episode_steps": 1e18}', '{"render_mode": "human"}'):
    row(7, "explore", "--env", "gym:FetchReach-v4", "--steps", "100", "--env-kwargs", kwargs, "--out", "e7", "--no-progress")
print(f"|  | (e7 written: {Path('e7').exists()}) | | |")
row(7, "explore", "--env", "gym:::", "--steps", "100")
row(7, "explore", "--env", "minigrid:MiniGrid-Empty-5x5-v0@99999999999999999999", "--steps", "100")
row(7, "train", "--env", "maze:corr.txt", "--steps", "2000", "--hyperparams", "learning_rate=1e18", "--no-progress", "--out", "t7")
Path("ragged").mkdir(); shutil.copytree("g2/runs", "ragged/runs"); shutil.copy("g2/reproduction.json", "ragged/")
Path("ragged/figure7.csv").write_text("x,y,visits\n1,2\n3,4,5,6\n")
for name in ("table1.json", "figure7.png"): shutil.copy(f"g2/{name}", "ragged/")
row(7, "report", "ragged", "--out", "rep7", show="(ragged/figure7.csv with ragged rows) novelty-pursuit report ragged --out rep7")
os.mkfifo("fifo.txt"); Path("big.txt").write_text("#" * (2**20 + 1))
for maze in ("/dev/zero", "fifo.txt", "big.txt"):
    row(7, "explore", "--env", f"maze:{maze}", "--steps", "100")
p = subprocess.run([PY, "-c", "import os, signal, sys, novelty_pursuit.cli.commands as c\n"
                    "line = c._train_line\n"
                    "def late(*a): os.kill(os.getpid(), signal.SIGINT); return line(*a)\n"
                    "c._train_line = late\n"
                    "from novelty_pursuit.cli import main; sys.exit(main(sys.argv[1:]))",
                    "train", "--env", "maze:corr.txt", "--steps", "200", "--no-progress", "--out", "t7s"],
                   capture_output=True, text=True, env=ENV)
print(f"| 7 | `novelty-pursuit train --env maze:corr.txt --steps 200 --out t7s`, SIGINT once it has finished | {p.returncode} | {last(p.stdout)[:80]}... |")
p = subprocess.run([PY, "-c", STOP, *T4[:-1], "t7r"], capture_output=True, text=True, env=ENV)
c = json.loads(Path("t7r/config.json").read_text()); c["seed"] = 7; Path("t7r/config.json").write_text(json.dumps(c))
row(7, "train", "--resume", "--out", "t7r", show="(t7r/config.json's seed edited) novelty-pursuit train --resume --out t7r")
Path("open.key").write_bytes(os.urandom(32)); os.chmod("open.key", 0o644)
p = subprocess.run([*NP, "train", "--env", "maze:corr.txt", "--steps", "400", "--checkpoint-interval", "200", "--no-progress",
                    "--out", "t7k"], capture_output=True, text=True, env={**ENV, "NOVELTY_PURSUIT_KEY": str(W3 / "open.key")})
print(f"| 7 | `NOVELTY_PURSUIT_KEY=open.key (mode 644) novelty-pursuit train ... --out t7k` | {p.returncode} | {last(p.stderr)} |")
link = "[x](javascript:alert(1))"
quiet("reproduce", *G, "--out", link); quiet("report", link, "--out", "rep7l")
md = Path("rep7l/report.md").read_text()
print(f"| 7 | `novelty-pursuit report '{link}' --out rep7l` | 0 | (a live link in report.md: {'[x](javascript' in md}) |")
# the run lock raced: two processes take the lock of the same folder at the same moment, 200 times
RACE = """import json, sys, time
from pathlib import Path
from novelty_pursuit.run.run_dir import RunLock
from novelty_pursuit.errors import NoveltyPursuitError
root, t0, trials = Path(sys.argv[1]), float(sys.argv[2]), int(sys.argv[3])
held = []
for k in range(trials):
    time.sleep(max(0.0, t0 + 0.1 * k - time.time() - 0.01))
    while time.time() < t0 + 0.1 * k:  # both at the same moment: spin the last 10 ms
        pass
    try:
        lock = RunLock(root / str(k)).acquire()
    except NoveltyPursuitError:
        continue
    start = time.time(); time.sleep(0.03); end = time.time(); lock.release()
    held.append((k, start, end))
print(json.dumps(held))
"""
for kind in ("stale", "fresh"):
    root = Path(f"race-{kind}"); trials = 200
    for k in range(trials):
        (root / str(k)).mkdir(parents=True)
        if kind == "stale":  # a crashed run's lock: a pid that is gone
            (root / str(k) / ".lock").write_text(json.dumps({"pid": 2**22 + 1, "host": socket.gethostname()}))
    t0 = time.time() + 3
    procs = [subprocess.Popen([PY, "-c", RACE, str(root), str(t0), str(trials)], stdout=subprocess.PIPE, text=True, env=ENV)
             for _ in range(2)]
    held = [{k: (a, b) for k, a, b in json.loads(p.communicate()[0])} for p in procs]
    twice = sum(1 for k in held[0] if k in held[1] and held[0][k][0] < held[1][k][1] and held[1][k][0] < held[0][k][1])
    both = sum(1 for k in held[0] if k in held[1])
    print(f"| 5 | two processes take the {kind} lock of one folder at once, {trials} trials | | held by both at once in "
          f"{twice} of {trials} (by one: {sum(1 for k in range(trials) if (k in held[0]) != (k in held[1]))}; by both "
          f"in turn: {both - twice}) |")
os.chdir("/"); shutil.rmtree(W3, ignore_errors=True)
