//! A picture of a map and flights, north up and east right, as SVG text.

use std::fmt::Write;

use crate::api::{SimulateReply, SimulateRequest};
use crate::window::Mode;
use crate::world::{ObstacleShape, Sensed, World};

/// Colour of each mode: the web page's (`web/js/modes.js`), so pictures and page agree.
pub fn colour(mode: Mode) -> &'static str {
    match mode {
        Mode::Holonomic => "#1f6fd1",
        Mode::Nonholonomic => "#e07b00",
        Mode::Hybrid => "#1a9a4b",
    }
}

/// Draw `world`, start and goal of `req`, and each flight in its mode's colour.
pub fn draw(world: &World, req: &SimulateRequest, flights: &[(Mode, &SimulateReply)]) -> String {
    // Frame: the bounds, else everything drawn, with a margin.
    let mut pts: Vec<[f64; 2]> = vec![req.start.position, req.goal.position];
    if let Some(b) = &world.bounds {
        pts.extend([b.min, b.max]);
    } else if let Some(e) = world.extent() {
        pts.extend([e.min, e.max]);
    }
    for (_, f) in flights {
        pts.extend(f.trajectory.iter().map(|p| p.position));
    }
    let (mut x0, mut x1, mut y0, mut y1) = (f64::MAX, f64::MIN, f64::MAX, f64::MIN);
    for p in &pts {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    let m = 10.0;
    let (x0, x1, y0, y1) = (x0 - m, x1 + m, y0 - m, y1 + m);
    let scale = 800.0 / (y1 - y0).max(x1 - x0);
    let (w, h) = ((y1 - y0) * scale, (x1 - x0) * scale);
    // Room above the map for the legend, below it for the scale bar.
    let top = 16.0 + 14.0 * flights.len() as f64;
    // Screen: east (y) to the right, north (x) up.
    let sx = |y: f64| (y - y0) * scale;
    let sy = |x: f64| (x1 - x) * scale;
    let mut s = String::new();
    let _ = writeln!(
        s,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w:.0}" height="{:.0}" viewBox="0 0 {w:.1} {:.1}" font-family="sans-serif" font-size="12">"#,
        h + top + 24.0,
        h + top + 24.0
    );
    let _ = writeln!(s, r##"<rect width="100%" height="100%" fill="#fff"/>"##);
    let _ = writeln!(s, r#"<g transform="translate(0 {top:.1})">"#);
    if let Some(b) = &world.bounds {
        let _ = writeln!(
            s,
            r##"<rect x="{:.1}" y="{:.1}" width="{:.1}" height="{:.1}" fill="none" stroke="#888" stroke-dasharray="4 3"/>"##,
            sx(b.min[1]),
            sy(b.max[0]),
            (b.max[1] - b.min[1]) * scale,
            (b.max[0] - b.min[0]) * scale
        );
    }
    for o in &world.obstacles {
        match &o.shape {
            ObstacleShape::Circle { center, radius } => {
                let _ = writeln!(
                    s,
                    r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="#555"/>"##,
                    sx(center[1]),
                    sy(center[0]),
                    radius * scale
                );
            }
            ObstacleShape::Rectangle { center, size, rotation } => {
                let (c, sn) = (rotation.cos(), rotation.sin());
                let corners: Vec<String> = [(1.0, 1.0), (1.0, -1.0), (-1.0, -1.0), (-1.0, 1.0)]
                    .iter()
                    .map(|(a, b)| {
                        let (lx, ly) = (a * size[0] / 2.0, b * size[1] / 2.0);
                        let (x, y) = (center[0] + lx * c - ly * sn, center[1] + lx * sn + ly * c);
                        format!("{:.1},{:.1}", sx(y), sy(x))
                    })
                    .collect();
                let _ = writeln!(s, r##"<polygon points="{}" fill="#555"/>"##, corners.join(" "));
            }
            ObstacleShape::Polygon { vertices, holes } if holes.is_empty() => {
                let pts: Vec<String> = vertices.iter().map(|v| format!("{:.1},{:.1}", sx(v[1]), sy(v[0]))).collect();
                let _ = writeln!(s, r##"<polygon points="{}" fill="#555"/>"##, pts.join(" "));
            }
            ObstacleShape::Polygon { vertices, holes } => {
                // One path through every ring, filled even-odd: the holes show through.
                let ring = |r: &[[f64; 2]]| {
                    let pts: Vec<String> = r.iter().map(|v| format!("{:.1},{:.1}", sx(v[1]), sy(v[0]))).collect();
                    format!("M{}Z", pts.join("L"))
                };
                let d: String = std::iter::once(vertices).chain(holes).map(|r| ring(r)).collect();
                let _ = writeln!(s, r##"<path d="{d}" fill="#555" fill-rule="evenodd"/>"##);
            }
            // Sensed obstacles are drawn as what the map holds: a dot per return, a square per cell.
            _ => match o.sensed() {
                Some(Sensed::Cells(c)) => {
                    let side = c.resolution * scale;
                    for (i, j) in c.occupied() {
                        let [x, y] = c.corner(i + 1, j);
                        let _ = writeln!(
                            s,
                            r##"<rect x="{:.1}" y="{:.1}" width="{side:.2}" height="{side:.2}" fill="#555"/>"##,
                            sx(y),
                            sy(x)
                        );
                    }
                }
                Some(Sensed::Points(p)) => {
                    for q in p.iter() {
                        let _ =
                            writeln!(s, r##"<circle cx="{:.1}" cy="{:.1}" r="1.5" fill="#555"/>"##, sx(q[1]), sy(q[0]));
                    }
                }
                None => {}
            },
        }
    }
    let g = req.goal.position;
    let _ = writeln!(
        s,
        r##"<circle cx="{:.1}" cy="{:.1}" r="{:.1}" fill="none" stroke="#e69f00" stroke-width="2"/>"##,
        sx(g[1]),
        sy(g[0]),
        req.goal.radius * scale
    );
    let p = req.start.position;
    let _ = writeln!(s, r##"<circle cx="{:.1}" cy="{:.1}" r="4" fill="#000"/>"##, sx(p[1]), sy(p[0]));
    for (mode, f) in flights {
        let pts: Vec<String> =
            f.trajectory.iter().map(|p| format!("{:.1},{:.1}", sx(p.position[1]), sy(p.position[0]))).collect();
        let _ = writeln!(
            s,
            r#"<polyline points="{}" fill="none" stroke="{}" stroke-width="2" stroke-opacity="0.8"/>"#,
            pts.join(" "),
            colour(*mode)
        );
    }
    // Scale bar: 50 m.
    let _ = writeln!(
        s,
        r##"<line x1="8" y1="{0:.1}" x2="{1:.1}" y2="{0:.1}" stroke="#000" stroke-width="2"/><text x="{2:.1}" y="{3:.1}">50 m, north up</text>"##,
        h + 14.0,
        8.0 + 50.0 * scale,
        14.0 + 50.0 * scale,
        h + 18.0
    );
    s.push_str("</g>\n");
    for (i, (mode, f)) in flights.iter().enumerate() {
        let _ = writeln!(
            s,
            r#"<text x="8" y="{:.1}" fill="{}">{}: {} in {:.1} s</text>"#,
            16.0 + 14.0 * i as f64,
            colour(*mode),
            mode.name(),
            f.outcome.name(),
            f.time
        );
    }
    s.push_str("</svg>\n");
    s
}
