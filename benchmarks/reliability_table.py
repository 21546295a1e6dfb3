"""The reliability table: bad inputs, interruptions, concurrent runs, resuming, rerun
against this checkout; prints a Markdown table (row | command | exit status | last line).

    .venv/bin/python benchmarks/reliability_table.py

Works in a temporary folder (about 3 minutes on 2 cores). The rows are issue 10's; each is
also a test under tests/reliability/. Ctrl-C is sent from Python to a new session's process
group, as a terminal does (a shell's background jobs ignore SIGINT).
"""
import json, os, shutil, signal, subprocess, sys, tempfile, time
from pathlib import Path
REPO = Path(__file__).resolve().parents[1]
W = Path(tempfile.mkdtemp(prefix="reliability-")); os.chdir(W)
ENV = {**os.environ, "PYTHONPATH": str(REPO / "src"), "SDL_VIDEODRIVER": "dummy"}
PY = sys.executable
NP = [PY, "-m", "novelty_pursuit.cli"]
def last(s): return (s.strip().splitlines() or [""])[-1]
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
row(3, "train", "--learning-rate", "inf", *T, "--out", "t3")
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
                      "--workers", "1", "--no-progress"], stderr=subprocess.PIPE, text=True, env=ENV, start_new_session=True)
time.sleep(15); os.killpg(p.pid, signal.SIGINT); t = time.time(); _, err = p.communicate(timeout=120)
print(f"| 9 | `novelty-pursuit reproduce table1 --out r9 --seeds 4 --methods novelty-pursuit --steps 200000 --workers 1`, SIGINT to the group after 15 s | {p.returncode} | {last(err)} (exit {time.time() - t:.1f} s after the signal; result.json files: {len(list(Path('r9').glob('runs/*/seed-*/result.json')))}; run folders started: {len(list(Path('r9').glob('runs/*/seed-*')))}) |")
# 10: Ctrl-C during train
p = subprocess.Popen([*NP, "train", "--env", "maze:corr.txt", "--method", "novelty-pursuit", "--steps", "20000", "--checkpoint-interval", "2000",
                      "--no-progress", "--out", "t10"], stderr=subprocess.PIPE, text=True, env=ENV, start_new_session=True)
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
