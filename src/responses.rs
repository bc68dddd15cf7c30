//! Step responses of the two response models side by side (`hdwa responses`): a lateral speed step
//! at hover and a turn-rate step at speed, stepped through `Response::step` exactly as the simulator
//! flies them, and drawn as small SVG line plots for docs/vehicle.md.

use crate::envelope::EnvelopeReading;
use crate::vehicle::{Command, Pose, Response, ResponseModel, State, Vehicle, Velocity};

/// One curve: a name, a colour and (t s, value) points.
pub struct Series {
    pub name: String,
    pub colour: &'static str,
    pub points: Vec<(f64, f64)>,
}

/// One plot: what it shows, its unit and its curves.
pub struct Plot {
    pub file: &'static str,
    pub title: &'static str,
    pub unit: &'static str,
    pub series: Vec<Series>,
}

const DT: f64 = 0.2;

fn fly(model: ResponseModel, start: Velocity, command: Command, seconds: f64) -> Vec<(f64, Pose)> {
    let vehicle = Vehicle { model, ..Vehicle::default() };
    let r = Response::new(&vehicle, DT, EnvelopeReading::Coordinated);
    let mut pose = r.pose(&State { x: 0.0, y: 0.0, heading: 0.0, velocity: start });
    let mut out = vec![(0.0, pose)];
    for k in 1..=(seconds / DT).round() as usize {
        pose = r.step(&pose, &command);
        out.push((k as f64 * DT, pose));
    }
    out
}

fn series(name: &str, colour: &'static str, flight: &[(f64, Pose)], value: impl Fn(&Pose) -> f64) -> Series {
    Series { name: name.into(), colour, points: flight.iter().map(|(t, p)| (*t, value(p))).collect() }
}

/// The three plots of docs/vehicle.md ("Step responses"): lateral speed at hover (0 to 3 m/s),
/// turn rate at 25 m/s (0 to 0.1 rad/s, within the envelope), and the side slip and bank of that
/// turn.
pub fn plots() -> Vec<Plot> {
    let (lags, ss) = (ResponseModel::Lags, ResponseModel::StateSpace);
    let sidestep = Command::new(0.0, 3.0, 0.0);
    let (a, b) = (fly(lags, Velocity::ZERO, sidestep, 15.0), fly(ss, Velocity::ZERO, sidestep, 15.0));
    let turn = Command::new(25.0, 0.0, 0.1);
    let cruise = Velocity::new(25.0, 0.0, 0.0);
    let (c, d) = (fly(lags, cruise, turn, 10.0), fly(ss, cruise, turn, 10.0));
    let deg = |x: f64| x.to_degrees();
    vec![
        Plot {
            file: "response-lateral-speed.svg",
            title: "Lateral speed step at hover: vy 0 to 3 m/s",
            unit: "m/s",
            series: vec![
                series("lags", "#1f77b4", &a, |p| p.state.velocity.vy),
                series("state space", "#d62728", &b, |p| p.state.velocity.vy),
                series("state space bank (deg / 10)", "#ff9896", &b, |p| deg(p.attitude.bank) / 10.0),
            ],
        },
        Plot {
            file: "response-turn-rate.svg",
            title: "Turn-rate step at 25 m/s: omega 0 to 0.1 rad/s",
            unit: "deg/s",
            series: vec![
                series("lags", "#1f77b4", &c, |p| deg(p.state.velocity.omega)),
                series("state space", "#d62728", &d, |p| deg(p.state.velocity.omega)),
            ],
        },
        Plot {
            file: "response-side-slip.svg",
            title: "That turn: side slip (beta = vy / vx) and bank",
            unit: "deg",
            series: vec![
                series("lags side slip", "#1f77b4", &c, |p| deg(p.state.velocity.vy / p.state.velocity.vx)),
                series("state space side slip", "#d62728", &d, |p| deg(p.state.velocity.vy / p.state.velocity.vx)),
                series("state space bank", "#ff9896", &d, |p| deg(p.attitude.bank)),
            ],
        },
    ]
}

/// A line plot, 640 x 300, axes from the data.
pub fn svg(plot: &Plot) -> String {
    let (w, h, left, top, right, bottom) = (640.0, 300.0, 60.0, 30.0, 20.0, 40.0);
    let all = || plot.series.iter().flat_map(|s| s.points.iter());
    let t_max = all().map(|p| p.0).fold(0.0, f64::max);
    let lo = all().map(|p| p.1).fold(0.0, f64::min);
    let hi = all().map(|p| p.1).fold(0.0, f64::max).max(lo + 1e-9) * 1.05;
    let x = |t: f64| left + (t / t_max) * (w - left - right);
    let y = |v: f64| top + (hi - v) / (hi - lo) * (h - top - bottom);
    let mut out = format!(
        "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w}\" height=\"{h}\" font-family=\"sans-serif\" font-size=\"12\">\n"
    );
    out += &format!(
        "<rect width=\"{w}\" height=\"{h}\" fill=\"white\"/>\n<text x=\"{left}\" y=\"18\" font-size=\"14\">{}</text>\n",
        plot.title
    );
    out += &format!("<line x1=\"{left}\" y1=\"{}\" x2=\"{}\" y2=\"{}\" stroke=\"#888\"/>\n", y(0.0), w - right, y(0.0));
    out += &format!("<line x1=\"{left}\" y1=\"{top}\" x2=\"{left}\" y2=\"{}\" stroke=\"#888\"/>\n", h - bottom);
    for i in 0..=4 {
        let v = lo + (hi - lo) * i as f64 / 4.0;
        out += &format!("<text x=\"{}\" y=\"{}\" text-anchor=\"end\">{v:.2}</text>\n", left - 4.0, y(v) + 4.0);
        let t = t_max * i as f64 / 4.0;
        out += &format!("<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">{t:.0}</text>\n", x(t), h - bottom + 16.0);
    }
    out += &format!(
        "<text x=\"{}\" y=\"{}\" text-anchor=\"middle\">t (s); values in {}</text>\n",
        (left + w - right) / 2.0,
        h - 6.0,
        plot.unit
    );
    for (i, s) in plot.series.iter().enumerate() {
        let path: Vec<String> = s.points.iter().map(|&(t, v)| format!("{:.1},{:.1}", x(t), y(v))).collect();
        out += &format!(
            "<polyline fill=\"none\" stroke=\"{}\" stroke-width=\"2\" points=\"{}\"/>\n",
            s.colour,
            path.join(" ")
        );
        // The legend sits mid-height on the right, where these step responses leave room.
        let ly = top + (h - top - bottom) / 2.0 - 8.0 * plot.series.len() as f64 + 16.0 * i as f64;
        out += &format!(
            "<line x1=\"{}\" y1=\"{ly}\" x2=\"{}\" y2=\"{ly}\" stroke=\"{}\" stroke-width=\"2\"/><text x=\"{}\" y=\"{}\">{}</text>\n",
            w - 230.0,
            w - 210.0,
            s.colour,
            w - 205.0,
            ly + 4.0,
            s.name
        );
    }
    out + "</svg>\n"
}

/// Time (s) a series first comes within 10 % of `target` (from zero), and its largest value.
pub fn rise_and_peak(s: &Series, target: f64) -> (Option<f64>, f64) {
    let rise = s.points.iter().find(|p| (p.1 - target).abs() <= 0.1 * target.abs()).map(|p| p.0);
    (rise, s.points.iter().map(|p| p.1).fold(f64::NEG_INFINITY, f64::max))
}
