//! A traffic network drawn from its network file (the paper's Fig. 5): the
//! junctions at their drawing positions, the source and the sink, every
//! one-way link as an arrow from its upstream node to its junction, leaving
//! along its departure heading and arriving along its arrival heading (one
//! bend where the two differ), drawn on the right of the line between the
//! nodes so that opposite links stay apart, and labelled with its name;
//! movements that have no link (they leave the network to the sink) as short
//! dashed stubs at their junction.
//!
//! In the SVG each link's label is a `<text>` with the link's name, each
//! node's label its name.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, VPos};

use empc::traffic::network::Heading;
use empc::traffic::Network;

use super::draw::{dashes, err, ipt, text_style, Metrics};
use super::geometry::Point;
use super::{ensure_fonts, PlotError};

/// Unit vector of a heading in drawing coordinates (y up).
fn unit(h: Heading) -> [f64; 2] {
    match h {
        Heading::N => [0.0, 1.0],
        Heading::E => [1.0, 0.0],
        Heading::S => [0.0, -1.0],
        Heading::W => [-1.0, 0.0],
    }
}

/// The polyline of a link in network coordinates: straight when it leaves
/// and arrives along the same heading, else one bend.
fn link_path(from: [f64; 2], to: [f64; 2], departs: Heading, arrives: Heading) -> Vec<[f64; 2]> {
    if departs == arrives {
        return vec![from, to];
    }
    let corner = match departs {
        Heading::E | Heading::W => [to[0], from[1]],
        Heading::N | Heading::S => [from[0], to[1]],
    };
    vec![from, corner, to]
}

/// The network as an SVG document of `width` x `height` pixels.
pub fn network_svg(
    net: &Network,
    title: &str,
    width: u32,
    height: u32,
) -> Result<String, PlotError> {
    ensure_fonts()?;
    let mut text = String::new();
    {
        let root = SVGBackend::with_string(&mut text, (width, height)).into_drawing_area();
        draw_network(&root, net, title)?;
        root.present().map_err(PlotError::render)?;
    }
    Ok(text)
}

/// The network as a PNG file of `width` x `height` pixels.
pub fn network_png(
    net: &Network,
    title: &str,
    path: impl AsRef<Path>,
    width: u32,
    height: u32,
) -> Result<(), PlotError> {
    ensure_fonts()?;
    let path = path.as_ref();
    let root = BitMapBackend::new(path, (width, height)).into_drawing_area();
    draw_network(&root, net, title)?;
    root.present().map_err(|e| PlotError::Io {
        path: path.display().to_string(),
        reason: e.to_string(),
    })
}

fn draw_network<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    net: &Network,
    title: &str,
) -> Result<(), PlotError> {
    let (width, height) = root.dim_in_pixel();
    let spec = &net.spec;
    let mut nodes: Vec<(String, [f64; 2])> = spec
        .junctions
        .iter()
        .map(|j| (j.name.clone(), [j.x, j.y]))
        .collect();
    nodes.push((spec.source.name.clone(), [spec.source.x, spec.source.y]));
    nodes.push((spec.sink.name.clone(), [spec.sink.x, spec.sink.y]));
    if let Some((name, _)) = nodes
        .iter()
        .find(|(_, p)| !(p[0].is_finite() && p[1].is_finite()))
    {
        return Err(PlotError::invalid(
            "network",
            format!("node `{name}` has a non-finite position"),
        ));
    }
    let pos = |name: &str| nodes.iter().find(|(n, _)| n == name).map(|(_, p)| *p);
    // World bounds padded by half a grid step.
    let (mut x0, mut x1, mut y0, mut y1) = (
        f64::INFINITY,
        f64::NEG_INFINITY,
        f64::INFINITY,
        f64::NEG_INFINITY,
    );
    for (_, p) in &nodes {
        x0 = x0.min(p[0]);
        x1 = x1.max(p[0]);
        y0 = y0.min(p[1]);
        y1 = y1.max(p[1]);
    }
    let pad = 0.45 * ((x1 - x0).max(y1 - y0)).max(1.0) / 3.0;
    let (x0, x1, y0, y1) = (x0 - pad, x1 + pad, y0 - pad, y1 + pad);
    let m = Metrics::new(width, height, 1.0);
    let top = m.title * 2.2;
    let bottom = m.legend * 2.4;
    let sx = width as f64 / (x1 - x0);
    let sy = (height as f64 - top - bottom) / (y1 - y0);
    let s = sx.min(sy);
    let ox = (width as f64 - s * (x1 - x0)) / 2.0;
    let oy = top + ((height as f64 - top - bottom) - s * (y1 - y0)) / 2.0;
    let map = |p: [f64; 2]| -> Point { [ox + (p[0] - x0) * s, oy + (y1 - p[1]) * s] };
    let node_r = m.px(26.0);
    let lane = m.px(12.0);

    root.fill(&WHITE).map_err(err)?;
    root.draw(&Text::new(
        title.to_string(),
        ipt([width as f64 / 2.0, top / 2.0]),
        text_style(m.title, BLACK, HPos::Center, VPos::Center),
    ))
    .map_err(err)?;
    let link_color = RGBColor(40, 90, 160);
    let line = m.px(3.0).max(1.0) as u32;
    // 1. Links: the path in pixels, moved to the right of travel.
    for (z, link) in spec.links.iter().enumerate() {
        let (Some(a), Some(b)) = (pos(&link.from), pos(&link.to)) else {
            return Err(PlotError::invalid(
                format!("links[{z}]"),
                "an end is not a node of the network",
            ));
        };
        let departs = link.departs.unwrap_or(link.heading);
        let world = link_path(a, b, departs, link.heading);
        let mut px: Vec<Point> = world.iter().map(|&p| map(p)).collect();
        // Right of travel: rotate the segment direction by -90 degrees
        // (pixel y points down).
        let shifted: Vec<Point> = (0..px.len())
            .map(|k| {
                let (p, q) = if k + 1 < px.len() {
                    (px[k], px[k + 1])
                } else {
                    (px[k - 1], px[k])
                };
                let (dx, dy) = (q[0] - p[0], q[1] - p[1]);
                let len = (dx * dx + dy * dy).sqrt().max(1e-9);
                let normal = [-dy / len, dx / len];
                [px[k][0] + lane * normal[0], px[k][1] + lane * normal[1]]
            })
            .collect();
        // A bend keeps both shifted legs: the corner moves by both normals.
        if shifted.len() == 3 {
            let n1 = [shifted[0][0] - px[0][0], shifted[0][1] - px[0][1]];
            let n2 = [shifted[2][0] - px[2][0], shifted[2][1] - px[2][1]];
            px[1] = [px[1][0] + n1[0] + n2[0], px[1][1] + n1[1] + n2[1]];
            px[0] = shifted[0];
            px[2] = shifted[2];
        } else {
            px = shifted;
        }
        // Stop short of the nodes' circles.
        trim(&mut px, node_r, true);
        trim(&mut px, node_r, false);
        root.draw(&PathElement::new(
            px.iter().map(|&p| ipt(p)).collect::<Vec<_>>(),
            link_color.stroke_width(line),
        ))
        .map_err(err)?;
        if let Some(head) = arrow_head(&px, m.px(16.0)) {
            root.draw(&Polygon::new(
                head.iter().map(|&p| ipt(p)).collect::<Vec<_>>(),
                link_color.filled(),
            ))
            .map_err(err)?;
        }
        // The label beside the middle of the longest leg, on the right.
        let (k, _) = (0..px.len() - 1)
            .map(|k| (k, dist(px[k], px[k + 1])))
            .fold((0, 0.0), |acc, v| if v.1 > acc.1 { v } else { acc });
        let (p, q) = (px[k], px[k + 1]);
        let mid = [(p[0] + q[0]) / 2.0, (p[1] + q[1]) / 2.0];
        let len = dist(p, q).max(1e-9);
        let normal = [-(q[1] - p[1]) / len, (q[0] - p[0]) / len];
        let at = [
            mid[0] + 1.6 * lane * normal[0],
            mid[1] + 1.6 * lane * normal[1],
        ];
        root.draw(&Text::new(
            link.name.clone(),
            ipt(at),
            text_style(m.annotation, link_color, HPos::Center, VPos::Center),
        ))
        .map_err(err)?;
    }
    // 2. Exit stubs: movements with no link leave to the sink.
    let mut stubs: Vec<(usize, Heading)> = Vec::new();
    let turning = spec.turning;
    for (w, link) in spec.links.iter().enumerate() {
        let j = net.link_junction[w];
        let h = link.heading;
        for (d, (heading, share)) in [
            (h.left(), turning.left),
            (h.right(), turning.right),
            (h, turning.straight),
        ]
        .into_iter()
        .enumerate()
        {
            if share > 0.0 && net.next[w][d].is_none() && !stubs.contains(&(j, heading)) {
                stubs.push((j, heading));
            }
        }
    }
    let exit_color = RGBColor(90, 90, 90);
    for &(j, heading) in &stubs {
        let junction = &spec.junctions[j];
        let c = map([junction.x, junction.y]);
        let u = unit(heading);
        let dir = [u[0], -u[1]];
        let a = [c[0] + dir[0] * node_r, c[1] + dir[1] * node_r];
        let b = [c[0] + dir[0] * 3.2 * node_r, c[1] + dir[1] * 3.2 * node_r];
        for dash in dashes(&[a, b], m.px(7.0), m.px(5.0)) {
            root.draw(&PathElement::new(
                dash.iter().map(|&p| ipt(p)).collect::<Vec<_>>(),
                exit_color.stroke_width(line),
            ))
            .map_err(err)?;
        }
    }
    // 3. Nodes: junctions as circles, the source and the sink as squares.
    for (k, (name, p)) in nodes.iter().enumerate() {
        let c = map(*p);
        let is_junction = k < spec.junctions.len();
        if is_junction {
            root.draw(&Circle::new(ipt(c), node_r as i32, WHITE.filled()))
                .map_err(err)?;
            root.draw(&Circle::new(
                ipt(c),
                node_r as i32,
                BLACK.stroke_width(line),
            ))
            .map_err(err)?;
        } else {
            let r = node_r * 0.9;
            let corners = [ipt([c[0] - r, c[1] - r]), ipt([c[0] + r, c[1] + r])];
            root.draw(&Rectangle::new(corners, RGBColor(235, 235, 235).filled()))
                .map_err(err)?;
            root.draw(&Rectangle::new(corners, BLACK.stroke_width(line)))
                .map_err(err)?;
        }
        root.draw(&Text::new(
            name.clone(),
            ipt(c),
            text_style(m.legend, BLACK, HPos::Center, VPos::Center),
        ))
        .map_err(err)?;
    }
    // 4. The key.
    let key = format!(
            "{} source, {} sink (dashed: movements without a link leave the network there); arrows: one-way links, capacity {} veh",
            spec.source.name, spec.sink.name, spec.capacity
        );
    root.draw(&Text::new(
        key,
        ipt([width as f64 / 2.0, height as f64 - bottom / 2.0]),
        text_style(m.annotation * 0.9, BLACK, HPos::Center, VPos::Center),
    ))
    .map_err(err)?;
    Ok(())
}

fn dist(a: Point, b: Point) -> f64 {
    ((a[0] - b[0]).powi(2) + (a[1] - b[1]).powi(2)).sqrt()
}

/// Shortens a polyline by `by` pixels at its start or end.
fn trim(px: &mut [Point], by: f64, start: bool) {
    let n = px.len();
    let (k, j) = if start { (0, 1) } else { (n - 1, n - 2) };
    let len = dist(px[k], px[j]);
    if len > 2.0 * by {
        let t = by / len;
        px[k] = [
            px[k][0] + t * (px[j][0] - px[k][0]),
            px[k][1] + t * (px[j][1] - px[k][1]),
        ];
    }
}

/// A filled triangle at the polyline's end, pointing along its last leg.
fn arrow_head(px: &[Point], size: f64) -> Option<Vec<Point>> {
    let (p, q) = (px[px.len() - 2], px[px.len() - 1]);
    let len = dist(p, q);
    if len < size {
        return None;
    }
    let d = [(q[0] - p[0]) / len, (q[1] - p[1]) / len];
    let base = [q[0] - size * d[0], q[1] - size * d[1]];
    let w = size * 0.45;
    Some(vec![
        q,
        [base[0] - w * d[1], base[1] + w * d[0]],
        [base[0] + w * d[1], base[1] - w * d[0]],
    ])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_toy_network_is_drawn_from_its_file() {
        let net = Network::toy();
        let svg = network_svg(&net, "toy network", 1200, 800).unwrap();
        // The contents of the <text> elements.
        let texts: Vec<&str> = svg
            .split("<text")
            .skip(1)
            .filter_map(|t| {
                t.split_once('>')
                    .and_then(|(_, rest)| rest.split_once("</text>"))
            })
            .map(|(content, _)| content.trim())
            .collect();
        for name in net
            .spec
            .links
            .iter()
            .map(|l| &l.name)
            .chain(net.spec.junctions.iter().map(|j| &j.name))
        {
            assert!(texts.contains(&name.as_str()), "{name}: {texts:?}");
        }
        // Link 10 leaves F eastward and arrives at D northbound: one bend.
        assert_eq!(
            link_path([1.0, 0.0], [2.0, 1.0], Heading::E, Heading::N),
            vec![[1.0, 0.0], [2.0, 0.0], [2.0, 1.0]]
        );
    }
}
