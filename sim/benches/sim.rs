//! Wall milliseconds per 20-s walking trial on one thread, and trials per
//! second on all cores. Run with `cargo xtask bench sim`.
//!
//! The one-thread figure is the best of five trials (the run least disturbed
//! by the machine), in wall time and, on Linux, in the thread's CPU time
//! (what a trial costs when other work shares the cores); the all-core
//! figure is one batch of trials through `Simulator::run_batch`.
//!
//! With `-- --vs-mujoco PYTHON` (what `cargo xtask bench sim --vs-mujoco`
//! runs, with the Python of the venv it installs), the same work in MuJoCo
//! too: the default gait's trace is written to `target/vs-mujoco/walk.csv`,
//! `tools/xtask/mujoco/mirror.py` builds the MuJoCo mirror of the robot from
//! the URDF and the servo profile and replays the trace's joint targets open
//! loop, for the learning simulation (`nominal`, the undriven joints welded)
//! and for the full robot (every joint on its servo, nothing perturbed), and
//! both engines' time per trial and their ratio are printed.

use std::path::{Path, PathBuf};
use std::process::Command;

use std::time::Instant;

use fuzzy_nostd::{Behaviour, Controller, Joint, WalkController, WalkParams};
use gaitlab_sim::{Environment, Gait, Job, ModelDetail, Simulator, Trace};

/// The CPU time this thread has run for, in ns, where Linux tells it
/// (`/proc/thread-self/schedstat`): on a machine shared with other work the
/// wall time of a trial includes the time the thread waited for a core.
fn thread_cpu_ns() -> Option<u64> {
    let text = std::fs::read_to_string("/proc/thread-self/schedstat").ok()?;
    text.split_whitespace().next()?.parse().ok()
}

/// The best wall time and the best CPU time (if known) of `runs` trials, in ms.
fn best_ms(sim: &Simulator, environment: &Environment, runs: u32) -> (f64, Option<f64>) {
    let gait = Gait::Walk(WalkParams::DEFAULT);
    let mut wall = f64::INFINITY;
    let mut cpu: Option<f64> = None;
    for seed in 0..runs {
        let cpu_start = thread_cpu_ns();
        let start = Instant::now();
        std::hint::black_box(sim.run(&gait, environment, u64::from(seed)));
        wall = wall.min(start.elapsed().as_secs_f64() * 1e3);
        if let (Some(a), Some(b)) = (cpu_start, thread_cpu_ns()) {
            let ms = b.saturating_sub(a) as f64 * 1e-6;
            cpu = Some(cpu.map_or(ms, |best| best.min(ms)));
        }
    }
    (wall, cpu)
}

fn main() {
    let args: Vec<String> = std::env::args().skip(1).collect();
    let python = args
        .iter()
        .position(|a| a == "--vs-mujoco")
        .map(|i| PathBuf::from(args.get(i + 1).expect("--vs-mujoco PYTHON")));
    let sim = Simulator::robovie_m().expect("the shipped robot loads");
    let s = sim.settings();
    println!(
        "settings: physics {} Hz, control {} Hz, {} solver iteration(s), {} s walking trial, default gait",
        s.physics_hz, s.control_hz, s.solver_iterations, s.walk_seconds
    );
    for name in ["nominal", "worn-servos"] {
        let environment = Environment::named(name).expect("built-in environment");
        let dof = sim.degrees_of_freedom(Behaviour::Walk, &environment);
        let runs = if name == "nominal" { 5 } else { 3 };
        let (ms, cpu) = best_ms(&sim, &environment, runs);
        let cpu = cpu.map_or(String::new(), |cpu| format!(", {cpu:.1} ms of CPU"));
        println!(
            "  {name:<12} {dof:>2} DOF  {ms:7.1} ms per trial on one thread (best of {runs}{cpu})"
        );
    }

    let nominal = Environment::nominal();
    let threads = rayon::current_num_threads();
    let jobs: Vec<Job<'_>> = (0..(8 * threads as u64))
        .map(|seed| Job {
            gait: Gait::Walk(WalkParams::DEFAULT),
            environment: &nominal,
            seed,
        })
        .collect();
    let start = Instant::now();
    std::hint::black_box(sim.run_batch(&jobs));
    let seconds = start.elapsed().as_secs_f64();
    println!(
        "  nominal batch: {} trials on {threads} threads in {seconds:.2} s = {:.1} trials/s",
        jobs.len(),
        jobs.len() as f64 / seconds
    );
    if let Some(python) = python {
        vs_mujoco(&sim, &python, threads, jobs.len() as f64 / seconds);
    }
}

/// The robot without any perturbation, every joint on its servo.
fn full_robot() -> Environment {
    Environment {
        name: "full".into(),
        description: "every joint on its servo, nothing perturbed".into(),
        model: ModelDetail::Full,
        ..Environment::nominal()
    }
}

/// One line of `mirror.py`'s output, as `key=value` pairs.
struct Mirror(Vec<(String, String)>);

impl Mirror {
    fn get(&self, key: &str) -> f64 {
        self.0
            .iter()
            .find(|(k, _)| k == key)
            .and_then(|(_, v)| v.parse().ok())
            .unwrap_or_else(|| panic!("mirror.py printed no {key}="))
    }
}

/// The same trials in gaitlab and in MuJoCo: time per trial and ratio.
fn vs_mujoco(sim: &Simulator, python: &Path, threads: usize, gaitlab_batch: f64) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"))
        .parent()
        .expect("sim/ lies in the workspace")
        .to_path_buf();
    let out = root.join("target").join("vs-mujoco");
    std::fs::create_dir_all(&out).expect("target/vs-mujoco");
    let gait = Gait::Walk(WalkParams::DEFAULT);
    let mut trace = Trace::default();
    sim.run_traced(&gait, &Environment::nominal(), 0, Some(&mut trace));
    let trace_path = out.join("walk.csv");
    let file = std::fs::File::create(&trace_path).expect("target/vs-mujoco/walk.csv");
    trace
        .write_csv(std::io::BufWriter::new(file))
        .expect("the trace is written");
    let driven: Vec<&str> = Joint::ALL
        .iter()
        .filter(|j| WalkController::DRIVEN_JOINTS.contains(**j))
        .map(|j| j.name())
        .collect();

    println!(
        "vs MuJoCo: the default gait's joint targets (target/vs-mujoco/walk.csv) replayed \
         open loop in MuJoCo's mirror of the robot (tools/xtask/mujoco/mirror.py; \
         MJCF in target/vs-mujoco/)"
    );
    println!(
        "  {:<8} {:>11} {:>22} {:>22} {:>14} {:>17}",
        "model", "DOF g / mj", "gaitlab ms (CPU)", "MuJoCo ms (CPU)", "ratio (CPU)", "x mm g / mj"
    );
    let mut mujoco_batch = None;
    for (model, environment) in [("nominal", Environment::nominal()), ("full", full_robot())] {
        let (wall, cpu) = best_ms(sim, &environment, if model == "nominal" { 5 } else { 3 });
        let result = sim.run(&gait, &environment, 0);
        let mut command = Command::new(python);
        command
            .arg(root.join("tools/xtask/mujoco/mirror.py"))
            .arg("--urdf")
            .arg(root.join("robots/robovie-m.urdf"))
            .arg("--servos")
            .arg(root.join("robots/robovie-m.servos.toml"))
            .arg("--trace")
            .arg(&trace_path)
            .args(["--model", model, "--driven", &driven.join(",")])
            .args(["--physics-hz", &sim.settings().physics_hz.to_string()])
            .args(["--control-hz", &sim.settings().control_hz.to_string()])
            .args(["--runs", "5"])
            .arg("--write-mjcf")
            .arg(out.join(format!("{model}.xml")));
        if model == "nominal" {
            command.args(["--threads", &threads.to_string()]);
        }
        let output = command.output().expect("mirror.py runs");
        assert!(
            output.status.success(),
            "mirror.py failed:\n{}",
            String::from_utf8_lossy(&output.stderr)
        );
        let text = String::from_utf8_lossy(&output.stdout);
        let line = text
            .lines()
            .find(|l| l.starts_with("mujoco "))
            .expect("mirror.py prints its figures");
        let mirror = Mirror(
            line.split_whitespace()
                .filter_map(|kv| kv.split_once('='))
                .map(|(k, v)| (k.to_owned(), v.to_owned()))
                .collect(),
        );
        let (mj_wall, mj_cpu) = (mirror.get("ms"), mirror.get("cpu_ms"));
        let cpu = cpu.unwrap_or(wall);
        println!(
            "  {model:<8} {:>5} / {:<3} {wall:>9.1} ({cpu:>7.1}) {mj_wall:>12.1} ({mj_cpu:>6.1}) \
             {:>5.2} ({:>5.2}) {:>8.0} / {:<6.0}",
            sim.degrees_of_freedom(Behaviour::Walk, &environment),
            mirror.get("dof"),
            wall / mj_wall,
            cpu / mj_cpu,
            result.x_mm,
            mirror.get("x_mm"),
        );
        if model == "nominal" {
            mujoco_batch = Some(mirror.get("batch_trials") / mirror.get("batch_s"));
        }
    }
    if let Some(mujoco_batch) = mujoco_batch {
        println!(
            "  nominal batch on {threads} threads: gaitlab {gaitlab_batch:.1} trials/s, \
             MuJoCo {mujoco_batch:.1} trials/s (ratio {:.2})",
            mujoco_batch / gaitlab_batch
        );
    }
    println!(
        "  What differs: contacts (MuJoCo's soft convex contacts and Newton solver against \
         Rapier's PGS, 1 iteration); servo integration (MuJoCo: explicit kp, force-limited, \
         implicit joint damping; gaitlab: Rapier's implicit joint spring, rest clamped to \
         torque_limit / stiffness, with latency, speed limit, deadband, backlash and gear \
         friction, of which the mirror models only the latency)."
    );
}
