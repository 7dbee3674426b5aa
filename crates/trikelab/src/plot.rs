//! The one plotting layer: SVG line plots and main-effects plots (no fonts
//! or system libraries needed) — axes with "nice" ticks, labelled, a
//! legend, one polyline per unbroken run of a series. Every figure of every
//! command is drawn here (docs/decisions/0003-plotting.md); the chain
//! sketches of `trike atlas`/`synthesize` are diagrams, not plots, and are
//! drawn by `render::topology`.

use std::fmt::Write as _;

/// One line of a plot.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label.
    pub name: String,
    /// Points (x, y); non-finite points break the line.
    pub points: Vec<(f64, f64)>,
    /// Dashed line.
    pub dashed: bool,
}

/// Tick positions covering [lo, hi] with a 1–2–5 step.
fn ticks(lo: f64, hi: f64) -> Vec<f64> {
    let span = (hi - lo).abs().max(1e-12);
    let raw = span / 6.0;
    let mag = 10f64.powf(raw.log10().floor());
    let step = [1.0, 2.0, 5.0, 10.0]
        .iter()
        .map(|m| m * mag)
        .find(|s| *s >= raw)
        .unwrap_or(10.0 * mag);
    let start = (lo / step).ceil() * step;
    let mut out = Vec::new();
    let mut t = start;
    while t <= hi + 1e-9 * span && out.len() < 50 {
        out.push(if t.abs() < 1e-12 * span { 0.0 } else { t });
        t += step;
    }
    out
}

use crate::render::xml_escape as esc;

const COLOURS: [&str; 6] = [
    "#1f5fa8", "#c0392b", "#27ae60", "#8e44ad", "#d68910", "#2c3e50",
];

/// The opening of an SVG document of `w` × `h` px on a white ground.
fn open(o: &mut String, w: f64, h: f64, font_size: u32) {
    let _ = writeln!(
        o,
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" viewBox=\"0 0 {w} {h}\" font-family=\"sans-serif\" font-size=\"{font_size}\">"
    );
    let _ = writeln!(o, "<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>");
}

/// One panel: a pixel rectangle and the data ranges it maps.
struct Axes {
    /// Left, top, right, bottom edges, px.
    left: f64,
    top: f64,
    right: f64,
    bottom: f64,
    x0: f64,
    x1: f64,
    y0: f64,
    y1: f64,
}

impl Axes {
    fn px(&self, x: f64) -> f64 {
        self.left + (x - self.x0) / (self.x1 - self.x0) * (self.right - self.left)
    }

    fn py(&self, y: f64) -> f64 {
        self.bottom - (y - self.y0) / (self.y1 - self.y0) * (self.bottom - self.top)
    }

    /// Vertical grid lines at `ticks` with their labels below the panel.
    fn x_grid(&self, o: &mut String, ticks: &[(f64, String)]) {
        for (t, label) in ticks {
            let x = self.px(*t);
            let _ = writeln!(
                o,
                "<line x1=\"{x:.1}\" y1=\"{}\" x2=\"{x:.1}\" y2=\"{:.1}\" stroke=\"#e5e5e5\"/>",
                self.top, self.bottom
            );
            let _ = writeln!(
                o,
                "<text x=\"{x:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
                self.bottom + 16.0,
                esc(label)
            );
        }
    }

    /// Horizontal grid lines at round values, labelled left of the panel
    /// when `labels`.
    fn y_grid(&self, o: &mut String, labels: bool) {
        for t in ticks(self.y0, self.y1) {
            let y = self.py(t);
            let _ = writeln!(
                o,
                "<line x1=\"{}\" y1=\"{y:.1}\" x2=\"{:.1}\" y2=\"{y:.1}\" stroke=\"#e5e5e5\"/>",
                self.left, self.right
            );
            if labels {
                let _ = writeln!(
                    o,
                    "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"end\">{}</text>",
                    self.left - 6.0,
                    y + 4.0,
                    fmt_tick(t)
                );
            }
        }
    }

    fn frame(&self, o: &mut String) {
        let _ = writeln!(
            o,
            "<rect x=\"{}\" y=\"{}\" width=\"{:.1}\" height=\"{:.1}\" fill=\"none\" stroke=\"#333\"/>",
            self.left,
            self.top,
            self.right - self.left,
            self.bottom - self.top
        );
    }

    /// A series as polylines, broken at non-finite points.
    fn series(&self, o: &mut String, points: &[(f64, f64)], colour: &str, dash: &str) {
        let mut run: Vec<String> = Vec::new();
        let flush = |run: &mut Vec<String>, o: &mut String| {
            if run.len() > 1 {
                let _ = writeln!(
                    o,
                    "<polyline points=\"{}\" fill=\"none\" stroke=\"{colour}\" stroke-width=\"2\"{dash}/>",
                    run.join(" ")
                );
            }
            run.clear();
        };
        for (x, y) in points {
            if x.is_finite() && y.is_finite() {
                run.push(format!("{:.1},{:.1}", self.px(*x), self.py(*y)));
            } else {
                flush(&mut run, o);
            }
        }
        flush(&mut run, o);
    }
}

/// The range of the finite points, widened where degenerate and padded by
/// 5 % in y.
fn data_range(points: &[(f64, f64)]) -> (f64, f64, f64, f64) {
    let finite: Vec<(f64, f64)> = points
        .iter()
        .copied()
        .filter(|(x, y)| x.is_finite() && y.is_finite())
        .collect();
    let (mut x0, mut x1, mut y0, mut y1) = finite.iter().fold(
        (
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::INFINITY,
            f64::NEG_INFINITY,
        ),
        |(a, b, c, d), (x, y)| (a.min(*x), b.max(*x), c.min(*y), d.max(*y)),
    );
    if finite.is_empty() {
        (x0, x1, y0, y1) = (0.0, 1.0, 0.0, 1.0);
    }
    if (x1 - x0).abs() < 1e-12 {
        x0 -= 1.0;
        x1 += 1.0;
    }
    if (y1 - y0).abs() < 1e-9 * y0.abs().max(1.0) {
        let pad = 0.5 * y0.abs().max(1e-3);
        y0 -= pad;
        y1 += pad;
    }
    let pad = 0.05 * (y1 - y0);
    (x0, x1, y0 - pad, y1 + pad)
}

/// Renders a line plot as an SVG document.
pub fn line_plot(title: &str, x_label: &str, y_label: &str, series: &[Series]) -> String {
    let (w, h) = (640.0, 420.0);
    let (ml, mr, mt, mb) = (70.0, 20.0, 40.0, 55.0);
    let all: Vec<(f64, f64)> = series
        .iter()
        .flat_map(|s| s.points.iter().copied())
        .collect();
    let (x0, x1, y0, y1) = data_range(&all);
    let ax = Axes {
        left: ml,
        top: mt,
        right: w - mr,
        bottom: h - mb,
        x0,
        x1,
        y0,
        y1,
    };
    let mut o = String::new();
    open(&mut o, w, h, 11);
    let _ = writeln!(
        o,
        "<text x=\"{}\" y=\"22\" text-anchor=\"middle\" font-size=\"14\">{}</text>",
        w / 2.0,
        esc(title)
    );
    let xt: Vec<(f64, String)> = ticks(x0, x1)
        .into_iter()
        .map(|t| (t, fmt_tick(t)))
        .collect();
    ax.x_grid(&mut o, &xt);
    ax.y_grid(&mut o, true);
    ax.frame(&mut o);
    let _ = writeln!(
        o,
        "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
        (ml + w - mr) / 2.0,
        h - 14.0,
        esc(x_label)
    );
    let _ = writeln!(
        o,
        "<text x=\"16\" y=\"{:.1}\" text-anchor=\"middle\" transform=\"rotate(-90 16 {:.1})\">{}</text>",
        (mt + h - mb) / 2.0,
        (mt + h - mb) / 2.0,
        esc(y_label)
    );
    for (i, s) in series.iter().enumerate() {
        let colour = COLOURS[i % COLOURS.len()];
        let dash = if s.dashed {
            " stroke-dasharray=\"6 4\""
        } else {
            ""
        };
        ax.series(&mut o, &s.points, colour, dash);
        let ly = mt + 16.0 + 16.0 * i as f64;
        let lx = ml + 12.0;
        let _ = writeln!(
            o,
            "<line x1=\"{lx}\" y1=\"{ly}\" x2=\"{}\" y2=\"{ly}\" stroke=\"{colour}\" stroke-width=\"2\"{dash}/>",
            lx + 22.0
        );
        let _ = writeln!(
            o,
            "<text x=\"{}\" y=\"{}\">{}</text>",
            lx + 28.0,
            ly + 4.0,
            esc(&s.name)
        );
    }
    o.push_str("</svg>\n");
    o
}

/// One panel of a main-effects plot: a factor and the mean response at
/// each of its levels.
#[derive(Debug, Clone)]
pub struct EffectsPanel {
    /// Label under the panel, e.g. `A (rank 2)`.
    pub label: String,
    /// Mean at levels 1, 2, …
    pub level_means: Vec<f64>,
}

/// A row of a main-effects plot: one response, its panels on a shared y
/// scale, and a reference (the grand mean) drawn dashed across them.
#[derive(Debug, Clone)]
pub struct EffectsRow {
    /// Response name (left of the row).
    pub name: String,
    /// One panel per factor.
    pub panels: Vec<EffectsPanel>,
    /// Grand mean.
    pub reference: f64,
}

/// A main-effects plot (Taguchi's factor-effect chart, the paper's Fig. 30
/// style): per response a row of panels, level on x, mean on a y scale
/// shared by the row, the grand mean dashed.
pub fn effects_plot(title: &str, rows: &[EffectsRow]) -> String {
    const PANEL_W: f64 = 140.0;
    const PANEL_H: f64 = 140.0;
    const LEFT: f64 = 70.0;
    const TOP: f64 = 40.0;
    const ROW_H: f64 = PANEL_H + 90.0;
    let nf = rows.iter().map(|r| r.panels.len()).max().unwrap_or(0);
    let w = LEFT + PANEL_W * nf as f64 + 20.0;
    let h = TOP + ROW_H * rows.len() as f64;
    let mut o = String::new();
    open(&mut o, w, h, 11);
    let _ = writeln!(
        o,
        "<text x=\"{LEFT}\" y=\"20\" font-size=\"13\">{}</text>",
        esc(title)
    );
    for (ri, r) in rows.iter().enumerate() {
        let top = TOP + ROW_H * ri as f64 + 20.0;
        let pts: Vec<(f64, f64)> = r
            .panels
            .iter()
            .flat_map(|p| p.level_means.iter().map(|&m| (0.0, m)))
            .chain(std::iter::once((0.0, r.reference)))
            .collect();
        let (_, _, y0, y1) = data_range(&pts);
        let _ = writeln!(
            o,
            "<text x=\"5\" y=\"{:.1}\">{}</text>",
            top - 8.0,
            esc(&r.name)
        );
        for (fi, p) in r.panels.iter().enumerate() {
            let n = p.level_means.len().max(2);
            let left = LEFT + PANEL_W * fi as f64;
            let ax = Axes {
                left: left + 4.0,
                top,
                right: left + PANEL_W - 4.0,
                bottom: top + PANEL_H,
                x0: 0.5,
                x1: n as f64 + 0.5,
                y0,
                y1,
            };
            let xt: Vec<(f64, String)> = (1..=p.level_means.len())
                .map(|l| (l as f64, l.to_string()))
                .collect();
            ax.x_grid(&mut o, &xt);
            ax.y_grid(&mut o, fi == 0);
            ax.frame(&mut o);
            let reference = [(0.5, r.reference), (n as f64 + 0.5, r.reference)];
            ax.series(&mut o, &reference, "#999", " stroke-dasharray=\"4 3\"");
            let pts: Vec<(f64, f64)> = p
                .level_means
                .iter()
                .enumerate()
                .map(|(l, &m)| ((l + 1) as f64, m))
                .collect();
            ax.series(&mut o, &pts, COLOURS[0], "");
            for &(l, m) in &pts {
                let _ = writeln!(
                    o,
                    "<circle cx=\"{:.1}\" cy=\"{:.1}\" r=\"3\" fill=\"{}\"/>",
                    ax.px(l),
                    ax.py(m),
                    COLOURS[0]
                );
            }
            let _ = writeln!(
                o,
                "<text x=\"{:.1}\" y=\"{:.1}\" text-anchor=\"middle\">{}</text>",
                left + PANEL_W / 2.0,
                top + PANEL_H + 34.0,
                esc(&p.label)
            );
        }
    }
    o.push_str("</svg>\n");
    o
}

fn fmt_tick(t: f64) -> String {
    let s = format!("{t:.4}");
    let s = s.trim_end_matches('0').trim_end_matches('.');
    if s == "-0" { "0".into() } else { s.to_string() }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn ticks_are_round_and_cover_the_range() {
        let t = ticks(-27.0, 27.0);
        assert!(
            t.contains(&0.0) && t.contains(&-20.0) && t.contains(&20.0),
            "{t:?}"
        );
        assert!(t.windows(2).all(|w| (w[1] - w[0] - 10.0).abs() < 1e-9));
    }

    #[test]
    fn plot_has_one_polyline_per_unbroken_run() {
        let s = vec![
            Series {
                name: "a".into(),
                points: vec![
                    (0.0, 0.0),
                    (1.0, 1.0),
                    (2.0, f64::NAN),
                    (3.0, 2.0),
                    (4.0, 3.0),
                ],
                dashed: false,
            },
            Series {
                name: "b<>".into(),
                points: vec![(0.0, 1.0), (4.0, 1.0)],
                dashed: true,
            },
        ];
        let svg = line_plot("t", "x", "y", &s);
        assert!(svg.starts_with("<svg") && svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<polyline").count(), 3);
        assert!(svg.contains("b&lt;&gt;"));
    }
}
