//! The paper's figures regenerated as SVG (`eppo figures`; in the CLI crate,
//! so that the library stays the maths).
//!
//! [`compute`] produces the data behind each figure with the paper's settings
//! (fewer runs with `quick`), and [`write()`] draws it with plotters' SVG backend.

use eppo::approx::{self, TaskName};
use eppo::bandit::learner::LearnerName;
use eppo::bandit::regret::{Curve, Protocol};
use eppo::bandit::Regime;
use eppo::core::parallel::Execution;
use eppo::experiment::{BanditRun, PolicyIteration, Regret};
pub use eppo::experiment::{
    FIG1_ALPHAS, FIG1_ITERATIONS, FIG2_ALPHAS, FIG2_BASELINES, FIG3_HORIZONS, FIG4_ALPHAS,
    SB_EPSILONS, SB_UCB_C, SWEEP_ALPHAS,
};
use eppo::numerics::random::normals;
use eppo::tabular::envs::EnvName;
use eppo::Error;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// Figure 1: the bandit policies per α (row) and iteration (column).
pub struct Fig1 {
    /// The arm values (read by the tests, not drawn).
    pub q: Vec<f64>,
    /// `policies[row][column]`.
    pub policies: Vec<Vec<Vec<f64>>>,
}

/// One panel of Figure 4: the sampled learning curves on one environment.
pub struct Fig4Panel {
    /// The environment.
    pub env: EnvName,
    /// Its optimal gain, drawn as a line.
    pub optimum: f64,
    /// Per α in [`FIG4_ALPHAS`]: mean and 95% half-width per iteration.
    pub curves: Vec<(Vec<f64>, Vec<f64>)>,
}

/// The α of the function-approximation figure (those of the results' tables).
pub const FA_ALPHAS: [f64; 6] = [-1.0, 0.0, 0.5, 1.0, 2.0, 5.0];

/// One panel of the function-approximation figure.
pub struct FaPanel {
    /// The task.
    pub task: TaskName,
    /// Runs averaged.
    pub runs: usize,
    /// Per α in [`FA_ALPHAS`], per iteration: the mean and 95% half-width
    /// (LQR: `J/J*` of the mean policy, ≥ 1, `None` where some run's policy
    /// is unstable; pendulum: the batch's average reward).
    pub curves: Vec<Vec<Option<(f64, f64)>>>,
}

/// The settings of a panel: the task's published defaults, or smaller with `quick`.
pub fn fa_settings(task: TaskName, alpha: f64, quick: bool, seed: u64) -> approx::Settings {
    let d = approx::Settings::for_task(task);
    let runs = match (quick, task) {
        (true, _) => 2,
        (false, TaskName::Pendulum) => 5,
        (false, _) => d.runs,
    };
    let (samples, iterations, features) = match (quick, task) {
        (true, TaskName::Pendulum) => (500, 5, 30),
        (true, _) => (d.samples.min(1000), d.iterations.min(20), d.features),
        (false, _) => (d.samples, d.iterations, d.features),
    };
    approx::Settings {
        alpha,
        runs,
        samples,
        iterations,
        features,
        seed,
        ..d
    }
}

/// The data behind every figure.
pub struct Figures {
    /// Figure 1.
    pub fig1: Fig1,
    /// Per α in [`SWEEP_ALPHAS`].
    pub regret: Vec<Curve>,
    /// UCB1 beside them.
    pub ucb: Curve,
    /// Per learner in [`FIG2_BASELINES`], on the same arms.
    pub baselines: Vec<Curve>,
    /// Sutton and Barto's testbed: ε-greedy per ε in [`SB_EPSILONS`] (their Fig. 2.2).
    pub sb_epsilon: Vec<Curve>,
    /// Their Fig. 2.4: UCB with c = [`SB_UCB_C`].
    pub sb_ucb: Curve,
    /// Figure 4, per environment.
    pub fig4: Vec<Fig4Panel>,
    /// LQR (1-D, 2-D) and the pendulum across [`FA_ALPHAS`].
    pub fa: Vec<FaPanel>,
    /// Regret runs and policy-iteration runs averaged.
    pub runs: (usize, usize),
    /// Runs on Sutton and Barto's testbed.
    pub sb_runs: usize,
}

/// Computes the data: 400 regret runs (2000 on Sutton and Barto's testbed)
/// and 10 policy-iteration runs, or 40 (200) and 3 with `quick`.
///
/// # Errors
/// Only if a solver rejects the paper's settings (it does not).
pub fn compute(quick: bool, seed: u64) -> Result<Figures, Error> {
    let q = normals(10, seed);
    let policies = FIG1_ALPHAS
        .iter()
        .map(|&a| {
            let mut s = BanditRun::fig1(a);
            s.step.q.clone_from(&q);
            let t = s.run()?;
            Ok(FIG1_ITERATIONS
                .iter()
                .map(|&n| t.trajectory.policies[n].clone())
                .collect())
        })
        .collect::<Result<Vec<_>, Error>>()?;
    let (regret_runs, pi_runs) = if quick { (40, 3) } else { (400, 10) };
    let curve = |alpha| -> Result<Curve, Error> {
        Ok(Regret::paper(alpha, regret_runs, seed)
            .run(&mut Execution::new().threads(0))?
            .curve)
    };
    let regret = SWEEP_ALPHAS
        .iter()
        .map(|&a| curve(Some(a)))
        .collect::<Result<Vec<_>, Error>>()?;
    let ucb = curve(None)?;
    let run =
        |r: Regret| -> Result<Curve, Error> { Ok(r.run(&mut Execution::new().threads(0))?.curve) };
    let baselines = FIG2_BASELINES
        .iter()
        .map(|&l| run(Regret::with_learner(l, regret_runs, seed)))
        .collect::<Result<Vec<_>, Error>>()?;
    let sb_runs = if quick {
        200
    } else {
        Protocol::SuttonBarto.sizes().runs
    };
    let testbed = |learner| Regret {
        protocol: Protocol::SuttonBarto,
        ..Regret::with_learner(learner, sb_runs, seed)
    };
    let sb_epsilon = SB_EPSILONS
        .iter()
        .map(|&e| {
            run(Regret {
                epsilon: Some(e),
                ..testbed(LearnerName::EpsilonGreedy)
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    let sb_ucb = run(Regret {
        ucb_c: Some(SB_UCB_C),
        ..testbed(LearnerName::Ucb)
    })?;
    let fig4 = EnvName::ALL
        .iter()
        .map(|&env| {
            let mut optimum = 0.0;
            let curves = FIG4_ALPHAS
                .iter()
                .map(|&alpha| {
                    let r = PolicyIteration {
                        runs: pi_runs,
                        seed,
                        ..PolicyIteration::fig4(env, alpha)
                    }
                    .run(&mut Execution::new().threads(0))?;
                    optimum = r.optimal_average_reward;
                    Ok((r.mean_average_reward, r.ci95))
                })
                .collect::<Result<Vec<_>, Error>>()?;
            Ok(Fig4Panel {
                env,
                optimum,
                curves,
            })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    let fa = [TaskName::Lqr1, TaskName::Lqr2, TaskName::Pendulum]
        .iter()
        .map(|&task| {
            let mut runs = 0;
            let curves = FA_ALPHAS
                .iter()
                .map(|&alpha| {
                    let s = fa_settings(task, alpha, quick, seed);
                    runs = s.runs;
                    let r = approx::run(&s.check()?, &mut Execution::new().threads(0))?;
                    Ok(match r.optimal_average_reward {
                        Some(j_star) => {
                            let b = &r.summary.exact_average_reward_mean;
                            b.mean
                                .iter()
                                .zip(&b.ci95)
                                .map(|(m, c)| {
                                    Some((m.as_ref()? / j_star, c.as_ref()? / j_star.abs()))
                                })
                                .collect()
                        }
                        None => {
                            let b = &r.summary.batch_average_reward;
                            b.mean
                                .iter()
                                .zip(&b.ci95)
                                .map(|(m, c)| Some((*m.as_ref()?, *c.as_ref()?)))
                                .collect()
                        }
                    })
                })
                .collect::<Result<Vec<_>, Error>>()?;
            Ok(FaPanel { task, runs, curves })
        })
        .collect::<Result<Vec<_>, Error>>()?;
    Ok(Figures {
        fig1: Fig1 { q, policies },
        regret,
        ucb,
        baselines,
        sb_epsilon,
        sb_ucb,
        fig4,
        fa,
        runs: (regret_runs, pi_runs),
        sb_runs,
    })
}

const COLORS: [RGBColor; 8] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
    RGBColor(255, 127, 14),
    RGBColor(23, 190, 207),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
];

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
/// Draws one figure from the data.
type Draw = fn(&Figures, &Area) -> Result<(), Error>;

fn alpha_label(a: f64) -> String {
    format!("α = {a}")
}

/// Writes the SVG files into `dir` (created if missing) and returns their paths.
///
/// # Errors
/// The folder cannot be created or a file cannot be written.
pub fn write(f: &Figures, dir: &Path) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Output {
        path: Some(dir.display().to_string()),
        cause: e.to_string(),
    })?;
    let files: [(&str, Draw, (u32, u32)); 9] = [
        ("fig1-bandit-alpha.svg", draw_fig1, (1300, 1500)),
        ("fig2-regret.svg", draw_fig2, (1000, 650)),
        ("fig2-baselines.svg", draw_fig2_baselines, (1000, 650)),
        ("sutton-barto-fig2.2.svg", draw_sb_epsilon, (1000, 1100)),
        ("sutton-barto-fig2.4.svg", draw_sb_ucb, (1000, 650)),
        ("fig3-regret-vs-alpha.svg", draw_fig3, (1000, 650)),
        ("fig4-learning-curves.svg", draw_fig4, (1800, 620)),
        ("figA1-alpha-parabola.svg", draw_fig_a1, (900, 650)),
        ("fig5-function-approximation.svg", draw_fig5, (1800, 620)),
    ];
    let mut paths = Vec::new();
    for (name, draw, size) in files {
        let path = dir.join(name);
        {
            let root = SVGBackend::new(&path, size).into_drawing_area();
            root.fill(&WHITE).map_err(Error::output)?;
            draw(f, &root)?;
            root.present().map_err(Error::output)?;
        }
        paths.push(path);
    }
    Ok(paths)
}

fn draw_fig1(f: &Figures, root: &Area) -> Result<(), Error> {
    let cells = titled_grid(
        root,
        "Bandit policy improvement, 10 arms, η = 2 (paper Fig. 1)",
        30,
        (FIG1_ALPHAS.len(), FIG1_ITERATIONS.len()),
    )?;
    for (i, cell) in cells.iter().enumerate() {
        let (row, col) = (i / FIG1_ITERATIONS.len(), i % FIG1_ITERATIONS.len());
        let p = &f.fig1.policies[row][col];
        let ymax = f.fig1.policies[row]
            .iter()
            .flatten()
            .cloned()
            .fold(0.0, f64::max)
            .max(0.15)
            * 1.05;
        let shape = eppo::bandit::regime(p);
        let caption = format!(
            "α = {}, iteration {}{}",
            FIG1_ALPHAS[row],
            FIG1_ITERATIONS[col],
            if col == 4 {
                format!(" ({})", short(shape))
            } else {
                String::new()
            }
        );
        let mut chart = ChartBuilder::on(cell)
            .caption(caption, ("sans-serif", 17))
            .margin(6)
            .x_label_area_size(22)
            .y_label_area_size(42)
            .build_cartesian_2d(-0.5f64..9.5f64, 0f64..ymax)
            .map_err(Error::output)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(WHITE)
            .x_labels(10)
            .y_labels(3)
            .x_label_formatter(&|x| format!("{:.0}", x))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(Error::output)?;
        let color = if col == 4 { COLORS[1] } else { COLORS[0] };
        chart
            .draw_series(p.iter().enumerate().map(|(a, &v)| {
                Rectangle::new(
                    [(a as f64 - 0.38, 0.0), (a as f64 + 0.38, v)],
                    color.filled(),
                )
            }))
            .map_err(Error::output)?;
    }
    Ok(())
}

fn short(r: Regime) -> &'static str {
    match r {
        Regime::NearlyDeterministic => "nearly deterministic",
        Regime::EpsilonGreedy => "ε-greedy",
        Regime::EpsilonElimination => "ε-elimination",
        Regime::ValueWeighted => "value-weighted",
        Regime::Uniform => "uniform",
    }
}

fn band_and_line<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    mean: &[f64],
    ci: &[f64],
    x0: f64,
    color: RGBColor,
    label: String,
    dashed: bool,
) -> Result<(), Error> {
    let xs = (0..mean.len()).map(|i| x0 + i as f64);
    let mut poly: Vec<(f64, f64)> = xs
        .clone()
        .zip(mean.iter().zip(ci))
        .map(|(x, (m, c))| (x, m + c))
        .collect();
    poly.extend(
        xs.clone()
            .zip(mean.iter().zip(ci))
            .map(|(x, (m, c))| (x, m - c))
            .rev(),
    );
    chart
        .draw_series(std::iter::once(Polygon::new(poly, color.mix(0.18))))
        .map_err(Error::output)?;
    let pts: Vec<(f64, f64)> = xs.zip(mean.iter().copied()).collect();
    let style = color.stroke_width(3);
    let series = if dashed {
        chart
            .draw_series(DashedLineSeries::new(pts, 10, 6, style))
            .map_err(Error::output)?
    } else {
        chart
            .draw_series(LineSeries::new(pts, style))
            .map_err(Error::output)?
    };
    series
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3)));
    Ok(())
}

type Chart2d<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

/// `root` under a title of `size` pixels, split evenly into `(rows, columns)` panels.
fn titled_grid<'b>(
    root: &Area<'b>,
    title: &str,
    size: i32,
    grid: (usize, usize),
) -> Result<Vec<Area<'b>>, Error> {
    let root = root
        .titled(title, ("sans-serif", size))
        .map_err(Error::output)?;
    Ok(root.split_evenly(grid))
}

/// The sizes, in pixels, of a chart with axis titles: fonts and label areas.
struct Look {
    caption: i32,
    margin: i32,
    x_area: i32,
    y_area: i32,
    labels: i32,
    descs: i32,
}

/// A figure's single chart.
const WHOLE: Look = Look {
    caption: 26,
    margin: 16,
    x_area: 52,
    y_area: 70,
    labels: 18,
    descs: 20,
};

/// One panel of a figure with several.
const PANEL: Look = Look {
    caption: 24,
    margin: 14,
    x_area: 50,
    y_area: 70,
    labels: 17,
    descs: 19,
};

/// A chart on `area` over `x × y`, captioned, with a light mesh and the axes' titles.
fn titled_chart<'a, 'b>(
    area: &'a Area<'b>,
    look: &Look,
    caption: impl AsRef<str>,
    (x, y): (std::ops::Range<f64>, std::ops::Range<f64>),
    (x_desc, y_desc): (&str, &str),
) -> Result<Chart2d<'a, 'b>, Error> {
    let mut chart = ChartBuilder::on(area)
        .caption(caption, ("sans-serif", look.caption))
        .margin(look.margin)
        .x_label_area_size(look.x_area)
        .y_label_area_size(look.y_area)
        .build_cartesian_2d(x, y)
        .map_err(Error::output)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc(x_desc)
        .y_desc(y_desc)
        .label_style(("sans-serif", look.labels))
        .axis_desc_style(("sans-serif", look.descs))
        .draw()
        .map_err(Error::output)?;
    Ok(chart)
}

/// The series legend, boxed, at `pos`.
fn legend<'a, 'b: 'a>(
    chart: &mut Chart2d<'a, 'b>,
    pos: SeriesLabelPosition,
    size: u32,
) -> Result<(), Error> {
    chart
        .configure_series_labels()
        .position(pos)
        .label_font(("sans-serif", size))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(Error::output)
}

fn draw_fig2(f: &Figures, root: &Area) -> Result<(), Error> {
    let t = f.ucb.mean.len();
    let shown: Vec<(f64, &Curve)> = SWEEP_ALPHAS
        .iter()
        .zip(&f.regret)
        .filter(|(a, _)| FIG2_ALPHAS.contains(a))
        .map(|(&a, c)| (a, c))
        .collect();
    let ymax = shown
        .iter()
        .map(|(_, c)| c.mean[t - 1] + c.ci95[t - 1])
        .chain(std::iter::once(f.ucb.mean[t - 1]))
        .fold(0.0, f64::max)
        * 1.08;
    let mut chart = titled_chart(
        root,
        &WHOLE,
        format!(
            "Mean pseudo-regret, 95% bands, 20 arms, {} runs (paper Fig. 2)",
            f.runs.0
        ),
        (1f64..t as f64, 0f64..ymax),
        ("step n", "regret C_n"),
    )?;
    for (i, (a, c)) in shown.iter().enumerate() {
        band_and_line(
            &mut chart,
            &c.mean,
            &c.ci95,
            1.0,
            COLORS[i % COLORS.len()],
            alpha_label(*a),
            false,
        )?;
    }
    band_and_line(
        &mut chart,
        &f.ucb.mean,
        &f.ucb.ci95,
        1.0,
        RGBColor(0, 0, 0),
        "UCB1".into(),
        true,
    )?;
    legend(&mut chart, SeriesLabelPosition::LowerRight, 18)?;
    Ok(())
}

/// Figure 2's baselines panel: the field's learners, UCB1 and the α that
/// regret least at the horizon, on the same arms.
fn draw_fig2_baselines(f: &Figures, root: &Area) -> Result<(), Error> {
    let t = f.ucb.mean.len();
    let (best, best_curve) = SWEEP_ALPHAS
        .iter()
        .zip(&f.regret)
        .min_by(|a, b| a.1.mean[t - 1].total_cmp(&b.1.mean[t - 1]))
        .expect("the sweep has α");
    let mut shown: Vec<(String, &Curve, bool)> = FIG2_BASELINES
        .iter()
        .zip(&f.baselines)
        .map(|(l, c)| (l.as_str().to_string(), c, false))
        .collect();
    shown.push(("UCB1".into(), &f.ucb, true));
    shown.push((
        format!("{} (least regret of the α sweep)", alpha_label(*best)),
        best_curve,
        false,
    ));
    let ymax = shown
        .iter()
        .map(|(_, c, _)| c.mean[t - 1] + c.ci95[t - 1])
        .fold(0.0, f64::max)
        * 1.08;
    let mut chart = titled_chart(
        root,
        &WHOLE,
        format!(
            "The field's baselines, mean pseudo-regret, 95% bands, 20 arms, {} runs",
            f.runs.0
        ),
        (1f64..t as f64, 0f64..ymax),
        ("step n", "regret C_n"),
    )?;
    for (i, (label, c, dashed)) in shown.into_iter().enumerate() {
        let color = if dashed {
            RGBColor(0, 0, 0)
        } else {
            COLORS[i % COLORS.len()]
        };
        band_and_line(&mut chart, &c.mean, &c.ci95, 1.0, color, label, dashed)?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperLeft, 18)?;
    Ok(())
}

/// The per-step curve `values` as a line from step 1.
fn step_line<'a, 'b>(
    chart: &mut Chart2d<'a, 'b>,
    values: &[f64],
    scale: f64,
    color: RGBColor,
    label: String,
) -> Result<(), Error> {
    let pts: Vec<(f64, f64)> = values
        .iter()
        .enumerate()
        .map(|(i, &v)| (i as f64 + 1.0, v * scale))
        .collect();
    chart
        .draw_series(LineSeries::new(pts, color.stroke_width(2)))
        .map_err(Error::output)?
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3)));
    Ok(())
}

/// Sutton and Barto's Figure 2.2: ε-greedy's average reward and % optimal action.
fn draw_sb_epsilon(f: &Figures, root: &Area) -> Result<(), Error> {
    let title = format!(
        "ε-greedy on the 10-armed testbed, {} runs (Sutton and Barto, Fig. 2.2)",
        f.sb_runs
    );
    let panels = titled_grid(root, &title, 26, (2, 1))?;
    let t = f.sb_ucb.mean.len();
    let top = f
        .sb_epsilon
        .iter()
        .flat_map(|c| c.average_reward.iter().copied())
        .fold(1.0, f64::max)
        * 1.05;
    // Per panel: its caption and axis, the curve's values, their scale and the axis' top.
    type Values = fn(&Curve) -> &[f64];
    let measures: [(&str, &str, Values, f64, f64); 2] = [
        (
            "Average reward",
            "average reward",
            |c| &c.average_reward,
            1.0,
            top,
        ),
        (
            "% optimal action",
            "% optimal action",
            |c| &c.optimal_action,
            100.0,
            100.0,
        ),
    ];
    for ((caption, axis, values, scale, ymax), area) in measures.into_iter().zip(panels.iter()) {
        let mut chart = titled_chart(
            area,
            &PANEL,
            caption,
            (1f64..t as f64, 0f64..ymax),
            ("steps", axis),
        )?;
        for (i, (&e, c)) in SB_EPSILONS.iter().zip(&f.sb_epsilon).enumerate() {
            step_line(&mut chart, values(c), scale, COLORS[i], format!("ε = {e}"))?;
        }
        legend(&mut chart, SeriesLabelPosition::LowerRight, 17)?;
    }
    Ok(())
}

/// Sutton and Barto's Figure 2.4: UCB (c = 2) against ε-greedy (ε = 0.1).
fn draw_sb_ucb(f: &Figures, root: &Area) -> Result<(), Error> {
    let t = f.sb_ucb.mean.len();
    let greedy = SB_EPSILONS
        .iter()
        .position(|&e| e == 0.1)
        .map(|i| &f.sb_epsilon[i])
        .expect("ε = 0.1 is drawn");
    let top = f
        .sb_ucb
        .average_reward
        .iter()
        .chain(&greedy.average_reward)
        .copied()
        .fold(1.0, f64::max)
        * 1.05;
    let mut chart = titled_chart(
        root,
        &WHOLE,
        format!(
            "UCB against ε-greedy on the 10-armed testbed, {} runs (Sutton and Barto, Fig. 2.4)",
            f.sb_runs
        ),
        (1f64..t as f64, 0f64..top),
        ("steps", "average reward"),
    )?;
    step_line(
        &mut chart,
        &f.sb_ucb.average_reward,
        1.0,
        COLORS[0],
        format!("UCB c = {SB_UCB_C}"),
    )?;
    step_line(
        &mut chart,
        &greedy.average_reward,
        1.0,
        COLORS[1],
        "ε-greedy ε = 0.1".into(),
    )?;
    legend(&mut chart, SeriesLabelPosition::LowerRight, 18)?;
    Ok(())
}

fn draw_fig3(f: &Figures, root: &Area) -> Result<(), Error> {
    let top = FIG3_HORIZONS
        .iter()
        .flat_map(|&h| f.regret.iter().map(move |c| c.mean[h - 1] + c.ci95[h - 1]))
        .fold(0.0, f64::max)
        * 1.08;
    let mut chart = titled_chart(
        root,
        &WHOLE,
        format!(
            "Regret after fixed horizons against α, {} runs (paper Fig. 3)",
            f.runs.0
        ),
        (-10.5f64..10.5f64, 0f64..top),
        ("α", "regret C_n"),
    )?;
    for (i, &h) in FIG3_HORIZONS.iter().enumerate() {
        let color = COLORS[i];
        let pts: Vec<(f64, f64)> = SWEEP_ALPHAS
            .iter()
            .zip(&f.regret)
            .map(|(&a, c)| (a, c.mean[h - 1]))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(3)))
            .map_err(Error::output)?
            .label(format!("n = {h} (dashed: UCB1)"))
            .legend(move |(x, y)| {
                PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3))
            });
        chart
            .draw_series(SWEEP_ALPHAS.iter().zip(&f.regret).map(|(&a, c)| {
                PathElement::new(
                    vec![
                        (a, c.mean[h - 1] - c.ci95[h - 1]),
                        (a, c.mean[h - 1] + c.ci95[h - 1]),
                    ],
                    color.stroke_width(2),
                )
            }))
            .map_err(Error::output)?;
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
            .map_err(Error::output)?;
        let u = f.ucb.mean[h - 1];
        chart
            .draw_series(DashedLineSeries::new(
                vec![(-10.5, u), (10.5, u)],
                8,
                6,
                color.stroke_width(2),
            ))
            .map_err(Error::output)?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperMiddle, 18)?;
    Ok(())
}

fn draw_fig4(f: &Figures, root: &Area) -> Result<(), Error> {
    let title = format!(
        "Sampled policy iteration, paper settings, mean and 95% band over {} runs (paper Fig. 4)",
        f.runs.1
    );
    let panels = titled_grid(root, &title, 26, (1, f.fig4.len()))?;
    for (panel, area) in f.fig4.iter().zip(panels.iter()) {
        let n = panel.curves[0].0.len();
        let (lo, hi) = panel
            .curves
            .iter()
            .flat_map(|(m, c)| m.iter().zip(c).flat_map(|(m, c)| [m - c, m + c]))
            .chain(std::iter::once(panel.optimum))
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
        let pad = (hi - lo) * 0.06;
        let mut chart = titled_chart(
            area,
            &PANEL,
            panel.env.as_str(),
            (1f64..n as f64, (lo - pad)..(hi + pad)),
            ("iteration", "average reward J(π)"),
        )?;
        for (i, ((m, c), &a)) in panel.curves.iter().zip(&FIG4_ALPHAS).enumerate() {
            band_and_line(&mut chart, m, c, 1.0, COLORS[i], alpha_label(a), false)?;
        }
        let opt = panel.optimum;
        chart
            .draw_series(DashedLineSeries::new(
                vec![(1.0, opt), (n as f64, opt)],
                10,
                6,
                BLACK.stroke_width(2),
            ))
            .map_err(Error::output)?
            .label(format!("optimum {opt:.4}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::LowerRight, 16)?;
    }
    Ok(())
}

fn draw_fig5(f: &Figures, root: &Area) -> Result<(), Error> {
    let panels = titled_grid(
        root,
        "Algorithm 1 with function approximation, mean and 95% band over runs",
        26,
        (1, f.fa.len()),
    )?;
    for (panel, area) in f.fa.iter().zip(panels.iter()) {
        let lqr = panel.task != TaskName::Pendulum;
        let n = panel.curves[0].len();
        let points = || panel.curves.iter().flatten().flatten();
        let (lo, hi) = points()
            .flat_map(|&(m, c)| [m - c, m + c])
            .fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| {
                (l.min(v), h.max(v))
            });
        // J/J* can be huge for the first, barely stable policies: show [1, 3].
        let (lo, hi) = if lqr { (0.98, hi.min(3.0)) } else { (lo, hi) };
        let pad = (hi - lo).max(1e-9) * 0.06;
        let caption = format!("{} ({} runs)", panel.task.as_str(), panel.runs);
        let mut chart = titled_chart(
            area,
            &PANEL,
            caption,
            (1f64..(n as f64).max(2.0), (lo - pad)..(hi + pad)),
            (
                "iteration",
                if lqr {
                    "J(mean policy) / J*"
                } else {
                    "batch average reward"
                },
            ),
        )?;
        let clip = |v: f64| v.clamp(lo - pad, hi + pad);
        for (i, (curve, &a)) in panel.curves.iter().zip(&FA_ALPHAS).enumerate() {
            let pts: Vec<(f64, f64, f64)> = curve
                .iter()
                .enumerate()
                .filter_map(|(k, p)| p.map(|(m, c)| ((k + 1) as f64, m, c)))
                .collect();
            let band: Vec<(f64, f64)> = pts
                .iter()
                .map(|&(x, m, c)| (x, clip(m + c)))
                .chain(pts.iter().rev().map(|&(x, m, c)| (x, clip(m - c))))
                .collect();
            chart
                .draw_series(std::iter::once(Polygon::new(band, COLORS[i].mix(0.15))))
                .map_err(Error::output)?;
            let color = COLORS[i];
            chart
                .draw_series(LineSeries::new(
                    pts.iter().map(|&(x, m, _)| (x, clip(m))),
                    color.stroke_width(2),
                ))
                .map_err(Error::output)?
                .label(alpha_label(a))
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(2))
                });
        }
        if lqr {
            chart
                .draw_series(DashedLineSeries::new(
                    vec![(1.0, 1.0), (n as f64, 1.0)],
                    10,
                    6,
                    BLACK.stroke_width(2),
                ))
                .map_err(Error::output)?
                .label("J* (Riccati)")
                .legend(|(x, y)| {
                    PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(2))
                });
        }
        legend(
            &mut chart,
            if lqr {
                SeriesLabelPosition::UpperRight
            } else {
                SeriesLabelPosition::LowerRight
            },
            16,
        )?;
    }
    Ok(())
}

fn draw_fig_a1(_: &Figures, root: &Area) -> Result<(), Error> {
    let mut chart = titled_chart(
        root,
        &Look {
            y_area: 60,
            ..WHOLE
        },
        "α-divergences on the parabola y = α(α − 1) (paper Fig. A1)",
        (-1.5f64..2.5f64, -0.5f64..4.0f64),
        ("α", "α(α − 1)"),
    )?;
    let curve = (0..=200).map(|i| {
        let a = -1.5 + 4.0 * f64::from(i) / 200.0;
        (a, a * (a - 1.0))
    });
    chart
        .draw_series(LineSeries::new(curve, BLACK.stroke_width(2)))
        .map_err(Error::output)?;
    let named = [
        (-1.0, "Neyman χ²"),
        (0.0, "reverse KL"),
        (0.5, "Hellinger"),
        (1.0, "KL"),
        (2.0, "Pearson χ²"),
    ];
    for (a, name) in named {
        let y = a * (a - 1.0);
        chart
            .draw_series(std::iter::once(
                EmptyElement::at((a, y))
                    + Circle::new((0, 0), 7, COLORS[1].filled())
                    + Text::new(
                        name,
                        (-30, if a == 0.5 { 14 } else { -30 }),
                        ("sans-serif", 20),
                    ),
            ))
            .map_err(Error::output)?;
    }
    Ok(())
}
