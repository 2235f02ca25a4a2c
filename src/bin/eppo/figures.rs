//! The paper's figures regenerated as SVG (`eppo figures`; part of the binary,
//! so that the library stays the maths).
//!
//! [`compute`] produces the data behind each figure with the paper's settings
//! (fewer runs with `quick`), and [`write`] draws it with plotters' SVG backend.

use eppo::bandit::Regime;
use eppo::envs::EnvName;
use eppo::regret::Curve;
use eppo::sampling::normals;
use eppo::settings::{BanditRun, PolicyIteration, Regret};
pub use eppo::settings::{
    FIG1_ALPHAS, FIG1_ITERATIONS, FIG2_ALPHAS, FIG3_HORIZONS, FIG4_ALPHAS, SWEEP_ALPHAS,
};
use eppo::Error;
use plotters::coord::types::RangedCoordf64;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

pub struct Fig1 {
    /// The arm values (read by tests/figures.rs, not drawn).
    #[allow(dead_code)]
    pub q: Vec<f64>,
    /// `policies[row][column]`.
    pub policies: Vec<Vec<Vec<f64>>>,
}

pub struct Fig4Panel {
    pub env: EnvName,
    pub optimum: f64,
    /// Per α in [`FIG4_ALPHAS`]: mean and 95% half-width per iteration.
    pub curves: Vec<(Vec<f64>, Vec<f64>)>,
}

/// The data behind every figure.
pub struct Figures {
    pub fig1: Fig1,
    /// Per α in [`SWEEP_ALPHAS`].
    pub regret: Vec<Curve>,
    pub ucb: Curve,
    pub fig4: Vec<Fig4Panel>,
    pub runs: (usize, usize),
}

/// Computes the data: 400 regret runs and 10 policy-iteration runs, or 40
/// and 3 with `quick`.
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
        Ok(Regret::paper(alpha, regret_runs, seed).run(|_| true)?.curve)
    };
    let regret = SWEEP_ALPHAS
        .iter()
        .map(|&a| curve(Some(a)))
        .collect::<Result<Vec<_>, Error>>()?;
    let ucb = curve(None)?;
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
                    .run(|_| true)?;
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
    Ok(Figures {
        fig1: Fig1 { q, policies },
        regret,
        ucb,
        fig4,
        runs: (regret_runs, pi_runs),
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

fn out_err<E: std::fmt::Display>(e: E) -> Error {
    Error::Output(e.to_string())
}

type Area<'a> = DrawingArea<SVGBackend<'a>, Shift>;
/// Draws one figure from the data.
type Draw = fn(&Figures, &Area) -> Result<(), Error>;

fn alpha_label(a: f64) -> String {
    format!("α = {a}")
}

/// Writes the five SVG files into `dir` (created if missing) and returns their paths.
///
/// # Errors
/// The folder cannot be created or a file cannot be written.
pub fn write(f: &Figures, dir: &Path) -> Result<Vec<PathBuf>, Error> {
    std::fs::create_dir_all(dir).map_err(|e| Error::Output(format!("{}: {e}", dir.display())))?;
    let files: [(&str, Draw, (u32, u32)); 5] = [
        ("fig1-bandit-alpha.svg", draw_fig1, (1300, 1500)),
        ("fig2-regret.svg", draw_fig2, (1000, 650)),
        ("fig3-regret-vs-alpha.svg", draw_fig3, (1000, 650)),
        ("fig4-learning-curves.svg", draw_fig4, (1800, 620)),
        ("figA1-alpha-parabola.svg", draw_fig_a1, (900, 650)),
    ];
    let mut paths = Vec::new();
    for (name, draw, size) in files {
        let path = dir.join(name);
        {
            let root = SVGBackend::new(&path, size).into_drawing_area();
            root.fill(&WHITE).map_err(out_err)?;
            draw(f, &root)?;
            root.present().map_err(out_err)?;
        }
        paths.push(path);
    }
    Ok(paths)
}

fn draw_fig1(f: &Figures, root: &Area) -> Result<(), Error> {
    let root = root
        .titled(
            "Bandit policy improvement, 10 arms, η = 2 (paper Fig. 1)",
            ("sans-serif", 30),
        )
        .map_err(out_err)?;
    let cells = root.split_evenly((FIG1_ALPHAS.len(), FIG1_ITERATIONS.len()));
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
            .map_err(out_err)?;
        chart
            .configure_mesh()
            .disable_x_mesh()
            .light_line_style(WHITE)
            .x_labels(10)
            .y_labels(3)
            .x_label_formatter(&|x| format!("{:.0}", x))
            .label_style(("sans-serif", 13))
            .draw()
            .map_err(out_err)?;
        let color = if col == 4 { COLORS[1] } else { COLORS[0] };
        chart
            .draw_series(p.iter().enumerate().map(|(a, &v)| {
                Rectangle::new(
                    [(a as f64 - 0.38, 0.0), (a as f64 + 0.38, v)],
                    color.filled(),
                )
            }))
            .map_err(out_err)?;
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
        .map_err(out_err)?;
    let pts: Vec<(f64, f64)> = xs.zip(mean.iter().copied()).collect();
    let style = color.stroke_width(3);
    let series = if dashed {
        chart
            .draw_series(DashedLineSeries::new(pts, 10, 6, style))
            .map_err(out_err)?
    } else {
        chart
            .draw_series(LineSeries::new(pts, style))
            .map_err(out_err)?
    };
    series
        .label(label)
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], color.stroke_width(3)));
    Ok(())
}

type Chart2d<'a, 'b> =
    ChartContext<'a, SVGBackend<'b>, Cartesian2d<RangedCoordf64, RangedCoordf64>>;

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
        .map_err(out_err)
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
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "Mean pseudo-regret, 95% bands, 20 arms, {} runs (paper Fig. 2)",
                f.runs.0
            ),
            ("sans-serif", 26),
        )
        .margin(16)
        .x_label_area_size(52)
        .y_label_area_size(70)
        .build_cartesian_2d(1f64..t as f64, 0f64..ymax)
        .map_err(out_err)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc("step n")
        .y_desc("regret C_n")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(out_err)?;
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

fn draw_fig3(f: &Figures, root: &Area) -> Result<(), Error> {
    let top = FIG3_HORIZONS
        .iter()
        .flat_map(|&h| f.regret.iter().map(move |c| c.mean[h - 1] + c.ci95[h - 1]))
        .fold(0.0, f64::max)
        * 1.08;
    let mut chart = ChartBuilder::on(root)
        .caption(
            format!(
                "Regret after fixed horizons against α, {} runs (paper Fig. 3)",
                f.runs.0
            ),
            ("sans-serif", 26),
        )
        .margin(16)
        .x_label_area_size(52)
        .y_label_area_size(70)
        .build_cartesian_2d(-10.5f64..10.5f64, 0f64..top)
        .map_err(out_err)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc("α")
        .y_desc("regret C_n")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(out_err)?;
    for (i, &h) in FIG3_HORIZONS.iter().enumerate() {
        let color = COLORS[i];
        let pts: Vec<(f64, f64)> = SWEEP_ALPHAS
            .iter()
            .zip(&f.regret)
            .map(|(&a, c)| (a, c.mean[h - 1]))
            .collect();
        chart
            .draw_series(LineSeries::new(pts.clone(), color.stroke_width(3)))
            .map_err(out_err)?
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
            .map_err(out_err)?;
        chart
            .draw_series(pts.iter().map(|&p| Circle::new(p, 4, color.filled())))
            .map_err(out_err)?;
        let u = f.ucb.mean[h - 1];
        chart
            .draw_series(DashedLineSeries::new(
                vec![(-10.5, u), (10.5, u)],
                8,
                6,
                color.stroke_width(2),
            ))
            .map_err(out_err)?;
    }
    legend(&mut chart, SeriesLabelPosition::UpperMiddle, 18)?;
    Ok(())
}

fn draw_fig4(f: &Figures, root: &Area) -> Result<(), Error> {
    let root = root
        .titled(
            &format!("Sampled policy iteration, paper settings, mean and 95% band over {} runs (paper Fig. 4)", f.runs.1),
            ("sans-serif", 26),
        )
        .map_err(out_err)?;
    let panels = root.split_evenly((1, f.fig4.len()));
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
        let mut chart = ChartBuilder::on(area)
            .caption(panel.env.as_str(), ("sans-serif", 24))
            .margin(14)
            .x_label_area_size(50)
            .y_label_area_size(70)
            .build_cartesian_2d(1f64..n as f64, (lo - pad)..(hi + pad))
            .map_err(out_err)?;
        chart
            .configure_mesh()
            .light_line_style(RGBColor(238, 238, 238))
            .x_desc("iteration")
            .y_desc("average reward J(π)")
            .label_style(("sans-serif", 17))
            .axis_desc_style(("sans-serif", 19))
            .draw()
            .map_err(out_err)?;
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
            .map_err(out_err)?
            .label(format!("optimum {opt:.4}"))
            .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 24, y)], BLACK.stroke_width(2)));
        legend(&mut chart, SeriesLabelPosition::LowerRight, 16)?;
    }
    Ok(())
}

fn draw_fig_a1(_: &Figures, root: &Area) -> Result<(), Error> {
    let mut chart = ChartBuilder::on(root)
        .caption(
            "α-divergences on the parabola y = α(α − 1) (paper Fig. A1)",
            ("sans-serif", 26),
        )
        .margin(16)
        .x_label_area_size(52)
        .y_label_area_size(60)
        .build_cartesian_2d(-1.5f64..2.5f64, -0.5f64..4.0f64)
        .map_err(out_err)?;
    chart
        .configure_mesh()
        .light_line_style(RGBColor(238, 238, 238))
        .x_desc("α")
        .y_desc("α(α − 1)")
        .label_style(("sans-serif", 18))
        .axis_desc_style(("sans-serif", 20))
        .draw()
        .map_err(out_err)?;
    let curve = (0..=200).map(|i| {
        let a = -1.5 + 4.0 * f64::from(i) / 200.0;
        (a, a * (a - 1.0))
    });
    chart
        .draw_series(LineSeries::new(curve, BLACK.stroke_width(2)))
        .map_err(out_err)?;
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
            .map_err(out_err)?;
    }
    Ok(())
}
