//! Energy-flow (Sankey) diagrams, one panel per system stacked top to bottom
//! ([`draw_sankey_panels`], laid out by [`layout`]): nodes in columns, flows as bands whose
//! width is proportional to the energy, the same scale in every panel, each node labelled
//! with its value.
//!
//! Layout: a node with no inflow is in column 0, any other one column right of its rightmost
//! source, and every node with no outflow (a sink: a loss or a use) in the last column,
//! labelled to its right. A flow that spans columns passes through a gap reserved for it in
//! each column between (so it never runs under a node). Within a column, entries are stacked
//! from the top in the order of their `rank` (a flow passing through takes its target's rank),
//! with a gap for the label above each node; at a node, bands leave and arrive in the order
//! of the entries they come from and go to, so bands cross only where the ranks make them.
//! Flows below `min_value` are left out, and with them nodes that have no flow left. A
//! label that would cover another label or a band goes to the node's right edge, or up with a
//! leader line.

use plotters::coord::Shift;
use plotters::prelude::*;
use plotters::style::text_anchor::{HPos, Pos, VPos};

use super::PlotError;
use super::axes::{self, DESC_PX, FONT, LABEL_PX, text_width};

/// What kind of energy a node holds (its colour and that of the bands into it).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum EnergyKind {
    Fuel,
    Mechanical,
    Electric,
    /// Energy held in a battery's store.
    Stored,
    /// Energy put to use (the service load).
    Service,
    Loss,
}

impl EnergyKind {
    fn colour(self) -> RGBColor {
        match self {
            EnergyKind::Fuel => RGBColor(255, 127, 14),
            EnergyKind::Mechanical => RGBColor(31, 119, 180),
            EnergyKind::Electric => RGBColor(44, 160, 44),
            EnergyKind::Stored => RGBColor(148, 103, 189),
            EnergyKind::Service => RGBColor(23, 190, 207),
            EnergyKind::Loss => RGBColor(150, 150, 150),
        }
    }
}

/// A node: its label (written before its value, `note` after it), kind and place in its
/// column (smaller ranks higher up).
#[derive(Debug, Clone, PartialEq)]
pub struct SankeyNode {
    pub label: String,
    pub note: String,
    pub kind: EnergyKind,
    pub rank: f64,
}

/// A flow of `value` from node `from` to node `to` (indices into the panel's nodes).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SankeyFlow {
    pub from: usize,
    pub to: usize,
    pub value: f64,
}

/// One diagram.
#[derive(Debug, Clone, PartialEq)]
pub struct SankeyPanel {
    pub title: String,
    pub nodes: Vec<SankeyNode>,
    pub flows: Vec<SankeyFlow>,
}

/// Gap between the entries of a column, px (room for a label above a node).
pub const GAP_PX: f64 = 17.0;
/// Width of a node's bar, px.
const NODE_W: f64 = 9.0;
/// Height of a panel's title line, px.
const TITLE_H: f64 = 24.0;
/// Space above a column's first entry (its label), px.
const TOP_PAD: f64 = 18.0;
const BOTTOM_PAD: f64 = 10.0;

/// An entry of a column: a node, or a flow passing through.
#[derive(Debug, Clone, Copy, PartialEq)]
enum Entry {
    Node(usize),
    Pass(usize),
}

/// Where everything of one panel goes, in px from the panel's top left (before scaling x).
#[derive(Debug, Clone)]
pub struct Layout {
    /// Column of each node (`None`: left out, no flow).
    pub column: Vec<Option<usize>>,
    pub columns: usize,
    /// Each node's value: the larger of its inflows and outflows.
    pub value: Vec<f64>,
    /// Flows kept (indices into the panel's flows).
    pub kept: Vec<usize>,
    /// Per column, its entries from the top with their values (units).
    entries: Vec<Vec<(Entry, f64)>>,
}

impl Layout {
    /// Height of the tallest column at `scale` px per unit, with its gaps.
    pub fn height(&self, scale: f64) -> f64 {
        self.entries
            .iter()
            .map(|c| {
                c.iter().map(|e| e.1).sum::<f64>() * scale
                    + c.len().saturating_sub(1) as f64 * GAP_PX
            })
            .fold(0.0, f64::max)
    }

    /// The largest column total (units).
    pub fn column_total(&self) -> f64 {
        self.entries
            .iter()
            .map(|c| c.iter().map(|e| e.1).sum::<f64>())
            .fold(0.0, f64::max)
    }
}

/// Lays a panel out (columns, entries and their order; heights in units, not yet scaled).
pub fn layout(p: &SankeyPanel, min_value: f64) -> Result<Layout, PlotError> {
    let n = p.nodes.len();
    for f in &p.flows {
        if f.from >= n || f.to >= n || f.from == f.to {
            return Err(PlotError::Input(format!(
                "sankey: flow {} → {} of panel {:?} does not join two nodes of its {n}",
                f.from, f.to, p.title
            )));
        }
    }
    let kept: Vec<usize> = (0..p.flows.len())
        .filter(|&i| p.flows[i].value.is_finite() && p.flows[i].value >= min_value)
        .collect();
    let mut inflow = vec![0.0; n];
    let mut outflow = vec![0.0; n];
    let mut used = vec![false; n];
    for &i in &kept {
        let f = p.flows[i];
        outflow[f.from] += f.value;
        inflow[f.to] += f.value;
        used[f.from] = true;
        used[f.to] = true;
    }
    // Columns by longest path from a source; more passes than nodes means a cycle.
    let mut col = vec![0usize; n];
    for pass in 0..=n {
        let mut changed = false;
        for &i in &kept {
            let f = p.flows[i];
            if col[f.to] < col[f.from] + 1 {
                col[f.to] = col[f.from] + 1;
                changed = true;
            }
        }
        if !changed {
            break;
        }
        if pass == n {
            return Err(PlotError::Input(format!(
                "sankey: the flows of panel {:?} go round in a circle",
                p.title
            )));
        }
    }
    let last = (0..n)
        .filter(|&i| used[i])
        .map(|i| col[i])
        .max()
        .unwrap_or(0);
    for i in 0..n {
        if used[i] && outflow[i] == 0.0 {
            col[i] = last;
        }
    }
    let value: Vec<f64> = (0..n).map(|i| inflow[i].max(outflow[i])).collect();
    // Sort key of an entry: rank, passing flows before nodes, index.
    type Keyed = ((f64, u8, usize), Entry, f64);
    let mut keyed: Vec<Vec<Keyed>> = vec![Vec::new(); last + 1];
    for i in (0..n).filter(|&i| used[i]) {
        keyed[col[i]].push(((p.nodes[i].rank, 1, i), Entry::Node(i), value[i]));
    }
    for &i in &kept {
        let f = p.flows[i];
        for k in &mut keyed[col[f.from] + 1..col[f.to]] {
            k.push(((p.nodes[f.to].rank, 0, i), Entry::Pass(i), f.value));
        }
    }
    let entries: Vec<Vec<(Entry, f64)>> = keyed
        .iter_mut()
        .map(|k| {
            k.sort_by(|a, b| {
                a.0.0
                    .total_cmp(&b.0.0)
                    .then(a.0.1.cmp(&b.0.1))
                    .then(a.0.2.cmp(&b.0.2))
            });
            k.iter().map(|(_, e, v)| (*e, *v)).collect()
        })
        .collect();
    Ok(Layout {
        column: (0..n).map(|i| used[i].then_some(col[i])).collect(),
        columns: last + 1,
        value,
        kept,
        entries,
    })
}

/// The px needed by panels laid out as `layouts` when the largest column total of all is
/// `flow_px` high (the same scale for all): `(scale px per unit, each panel's height)`.
pub fn heights(layouts: &[Layout], flow_px: f64) -> (f64, Vec<f64>) {
    let total = layouts.iter().map(Layout::column_total).fold(0.0, f64::max);
    let scale = if total > 0.0 { flow_px / total } else { 1.0 };
    let h = layouts
        .iter()
        .map(|l| TITLE_H + TOP_PAD + l.height(scale) + BOTTOM_PAD)
        .collect();
    (scale, h)
}

/// The panels as an SVG document `width` px wide, as tall as [`heights`] needs when the
/// largest column total is `flow_px` high (see [`draw_sankey_panels`]).
pub fn sankey_panels(
    title: &str,
    panels: &[SankeyPanel],
    min_value: f64,
    flow_px: f64,
    value_label: &dyn Fn(f64) -> String,
    width: u32,
) -> Result<String, PlotError> {
    let layouts: Vec<Layout> = panels
        .iter()
        .map(|p| layout(p, min_value))
        .collect::<Result<_, _>>()?;
    let (_, hs) = heights(&layouts, flow_px);
    let height = TITLE_PX_TOTAL + hs.iter().sum::<f64>().ceil() as u32;
    super::render(
        super::Size::new(width, height.max(super::MIN_HEIGHT)),
        |area| draw_sankey_panels(area, title, panels, min_value, flow_px, value_label),
    )
}

/// Height of the figure's title, px (plotters' `titled` at the title size, with margins).
const TITLE_PX_TOTAL: u32 = axes::TITLE_PX + 16;

/// Draws `panels` top to bottom under `title`, each with the height [`heights`] gives at
/// `flow_px`; node values written by `value_label`; sinks are labelled to their right.
pub fn draw_sankey_panels<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    title: &str,
    panels: &[SankeyPanel],
    min_value: f64,
    flow_px: f64,
    value_label: &dyn Fn(f64) -> String,
) -> Result<(), PlotError> {
    let body = axes::title(area, title)?;
    let layouts: Vec<Layout> = panels
        .iter()
        .map(|p| layout(p, min_value))
        .collect::<Result<_, _>>()?;
    if panels.is_empty() || layouts.iter().all(|l| l.kept.is_empty()) {
        return axes::no_data_note(&body);
    }
    let (scale, hs) = heights(&layouts, flow_px);
    let mut rest = body;
    for ((p, l), h) in panels.iter().zip(&layouts).zip(&hs) {
        let (top, below) = rest.split_vertically(h.round() as i32);
        draw_panel(&top, p, l, scale, value_label)?;
        rest = below;
    }
    Ok(())
}

/// The sample points of a band's edge from `(x0, y0)` to `(x1, y1)` (a cubic with
/// horizontal ends).
fn edge(x0: f64, y0: f64, x1: f64, y1: f64) -> Vec<(f64, f64)> {
    let xm = 0.5 * (x0 + x1);
    (0..=16)
        .map(|k| {
            let t = k as f64 / 16.0;
            let u = 1.0 - t;
            let x = u * u * u * x0 + 3.0 * u * u * t * xm + 3.0 * u * t * t * xm + t * t * t * x1;
            let y = u * u * u * y0 + 3.0 * u * u * t * y0 + 3.0 * u * t * t * y1 + t * t * t * y1;
            (x, y)
        })
        .collect()
}

// long: the layout passes (entries, band offsets, bands, nodes, labels) share one node and band
// geometry, and labels keep off the bands drawn before them.
fn draw_panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    p: &SankeyPanel,
    l: &Layout,
    scale: f64,
    value_label: &dyn Fn(f64) -> String,
) -> Result<(), PlotError> {
    let (w, area_h) = area.dim_in_pixel();
    let title_font = (FONT, DESC_PX + 1)
        .into_font()
        .color(&BLACK)
        .pos(Pos::new(HPos::Left, VPos::Top));
    area.draw(&Text::new(p.title.clone(), (4, 4), title_font))?;
    let sink_label_w = (0..p.nodes.len())
        .filter(|&i| l.column[i] == Some(l.columns - 1))
        .map(|i| text_width(&node_text(p, l, i, value_label), LABEL_PX))
        .max()
        .unwrap_or(0) as f64
        + 12.0;
    let x_left = 6.0;
    let x_right = (w as f64 - sink_label_w - NODE_W).max(x_left + 50.0);
    let step = if l.columns > 1 {
        (x_right - x_left) / (l.columns - 1) as f64
    } else {
        0.0
    };
    let x_of = |c: usize| x_left + c as f64 * step;
    // Entry positions.
    let mut y_node = vec![0.0; p.nodes.len()];
    let mut y_pass: std::collections::HashMap<(usize, usize), f64> = Default::default();
    for (c, col) in l.entries.iter().enumerate() {
        let mut y = TITLE_H + TOP_PAD;
        for (e, v) in col {
            match e {
                Entry::Node(i) => y_node[*i] = y,
                Entry::Pass(f) => {
                    y_pass.insert((*f, c), y);
                }
            }
            y += v * scale + GAP_PX;
        }
    }
    // The y of flow f where it enters column c (its target or a gap it passes through).
    let y_at = |f: usize, c: usize| -> f64 {
        let fl = p.flows[f];
        if l.column[fl.to] == Some(c) {
            y_node[fl.to]
        } else {
            y_pass[&(f, c)]
        }
    };
    // Band offsets at each node: outflows ordered by where they go next, inflows by where
    // they come from.
    let mut out_off = vec![0.0; p.flows.len()];
    let mut in_off = vec![0.0; p.flows.len()];
    for i in 0..p.nodes.len() {
        let Some(c) = l.column[i] else { continue };
        let mut outs: Vec<usize> = l
            .kept
            .iter()
            .copied()
            .filter(|&f| p.flows[f].from == i)
            .collect();
        outs.sort_by(|&a, &b| y_at(a, c + 1).total_cmp(&y_at(b, c + 1)));
        let mut o = 0.0;
        for f in outs {
            out_off[f] = o;
            o += p.flows[f].value * scale;
        }
    }
    for i in 0..p.nodes.len() {
        let Some(c) = l.column[i] else { continue };
        let mut ins: Vec<usize> = l
            .kept
            .iter()
            .copied()
            .filter(|&f| p.flows[f].to == i)
            .collect();
        let from_y = |f: usize| {
            let fl = p.flows[f];
            let cf = l.column[fl.from].unwrap_or(0);
            if cf + 1 == c {
                y_node[fl.from] + out_off[f]
            } else {
                y_pass[&(f, c - 1)]
            }
        };
        ins.sort_by(|&a, &b| from_y(a).total_cmp(&from_y(b)));
        let mut o = 0.0;
        for f in ins {
            in_off[f] = o;
            o += p.flows[f].value * scale;
        }
    }
    // Bands, drawn before the nodes; each one's top edge and thickness kept, so that labels
    // can keep off them.
    let mut bands: Vec<(Vec<(f64, f64)>, f64)> = Vec::new();
    for &f in &l.kept {
        let fl = p.flows[f];
        let (Some(c0), Some(c1)) = (l.column[fl.from], l.column[fl.to]) else {
            continue;
        };
        // At least a pixel, so that a drawn flow is seen (its label gives its value).
        let t = (fl.value * scale).max(1.0);
        let colour = p.nodes[fl.to].kind.colour().mix(0.42);
        let mut x = x_of(c0) + NODE_W;
        let mut y = y_node[fl.from] + out_off[f];
        for c in c0 + 1..=c1 {
            let (x1, y1) = if c == c1 {
                (x_of(c), y_node[fl.to] + in_off[f])
            } else {
                (x_of(c), y_pass[&(f, c)])
            };
            let mut pts = edge(x, y, x1, y1);
            let mut top = pts.clone();
            if c < c1 {
                top.push((x1 + NODE_W, y1));
            }
            bands.push((top, t));
            let bottom: Vec<(f64, f64)> = edge(x, y + t, x1, y1 + t).into_iter().rev().collect();
            pts.extend(bottom);
            if c < c1 {
                // Straight through the gap of width NODE_W.
                pts.splice(17..17, [(x1 + NODE_W, y1), (x1 + NODE_W, y1 + t)]);
            }
            let poly: Vec<(i32, i32)> = pts
                .iter()
                .map(|(a, b)| (a.round() as i32, b.round() as i32))
                .collect();
            area.draw(&Polygon::new(poly, colour.filled()))?;
            x = x1 + NODE_W;
            y = y1;
        }
    }
    // Nodes, then their labels: sinks to their right; any other node's above it, or, where
    // that would cover a label already placed, ending at the node's right edge, or raised
    // with a leader line down to the node.
    let mut order: Vec<usize> = (0..p.nodes.len())
        .filter(|&i| l.column[i].is_some())
        .collect();
    order.sort_by_key(|&i| l.column[i] != Some(l.columns - 1));
    let mut placed: Vec<[i32; 4]> = Vec::new();
    let overlaps = |b: &[i32; 4], placed: &[[i32; 4]]| {
        placed
            .iter()
            .any(|q| b[0] < q[2] && q[0] < b[2] && b[1] < q[3] && q[1] < b[3])
    };
    // Whether a label box would lie on a band (a segment's y range, thickness included,
    // meets the box where their x ranges meet).
    let on_band = |b: &[i32; 4]| {
        let (x0, y0, x1, y1) = (b[0] as f64, b[1] as f64, b[2] as f64, b[3] as f64);
        bands.iter().any(|(top, t)| {
            top.windows(2).any(|w| {
                let ((xa, ya), (xb, yb)) = (w[0], w[1]);
                xa.max(xb) > x0 && xa.min(xb) < x1 && ya.min(yb) < y1 && ya.max(yb) + t > y0
            })
        })
    };
    let lh = LABEL_PX as i32 + 2;
    for &i in &order {
        let Some(c) = l.column[i] else { continue };
        let y = y_node[i];
        let x = x_of(c);
        let h = (l.value[i] * scale).max(1.0);
        area.draw(&Rectangle::new(
            [
                (x.round() as i32, y.round() as i32),
                ((x + NODE_W).round() as i32, (y + h).round() as i32),
            ],
            p.nodes[i].kind.colour().filled(),
        ))?;
        let text = node_text(p, l, i, value_label);
        let tw = text_width(&text, LABEL_PX) as i32;
        if c == l.columns - 1 {
            let font = (FONT, LABEL_PX)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Center));
            let at = ((x + NODE_W + 5.0) as i32, (y + 0.5 * h) as i32);
            placed.push([at.0, at.1 - lh / 2, at.0 + tw, at.1 + lh / 2]);
            area.draw(&Text::new(text, at, font))?;
            continue;
        }
        let (xl, xr, yb) = (x as i32, (x + NODE_W) as i32, (y - 3.0) as i32);
        let yt = (y + h + 3.0) as i32;
        // Above the node (raise > 0: on a leader line), at either edge, or hanging under it
        // (raise < 0: −1 right under it, further down on a leader line).
        let mut candidates = vec![
            ([xl, yb - lh, xl + tw, yb], HPos::Left, 0),
            ([xr - tw, yb - lh, xr, yb], HPos::Right, 0),
        ];
        for k in 1..=3 {
            candidates.push((
                [xl, yb - (k + 1) * lh, xl + tw, yb - k * lh],
                HPos::Left,
                k * lh,
            ));
        }
        candidates.push(([xl, yt, xl + tw, yt + lh], HPos::Left, -1));
        for k in 1..=3 {
            candidates.push((
                [xl, yt + k * lh, xl + tw, yt + (k + 1) * lh],
                HPos::Left,
                -1 - k * lh,
            ));
        }
        for k in 1..=3 {
            candidates.push((
                [xr - tw, yb - (k + 1) * lh, xr, yb - k * lh],
                HPos::Right,
                k * lh,
            ));
        }
        // The first place clear of labels and bands; else the first clear of labels, on a
        // white ground so that the band under it does not cross the text.
        let free = |b: &[i32; 4]| {
            !overlaps(b, &placed)
                && b[0] >= 0
                && b[1] >= 0
                && b[2] <= w as i32
                && b[3] <= area_h as i32
        };
        let clear = candidates.iter().find(|(b, _, _)| free(b) && !on_band(b));
        let (bx, anchor, raise) = *clear
            .or_else(|| candidates.iter().find(|(b, _, _)| free(b)))
            .unwrap_or(&candidates[0]);
        placed.push(bx);
        if clear.is_none() {
            area.draw(&Rectangle::new(
                [(bx[0] - 2, bx[1]), (bx[2] + 2, bx[3])],
                WHITE.mix(0.85).filled(),
            ))?;
        }
        let grey = RGBColor(90, 90, 90).stroke_width(1);
        if raise < 0 {
            let top = yt - 1 - raise;
            if raise < -1 {
                area.draw(&PathElement::new(
                    vec![(xl + 2, (y + h) as i32), (xl + 2, top + lh / 2)],
                    grey,
                ))?;
            }
            let font = (FONT, LABEL_PX)
                .into_font()
                .color(&BLACK)
                .pos(Pos::new(HPos::Left, VPos::Top));
            let at_x = xl + if raise < -1 { 5 } else { 0 };
            area.draw(&Text::new(text, (at_x, top), font))?;
            continue;
        }
        let right = matches!(anchor, HPos::Right);
        if raise > 0 {
            let lx = if right { xr - 2 } else { xl + 2 };
            area.draw(&PathElement::new(
                vec![(lx, yb - raise + 1), (lx, y as i32)],
                grey,
            ))?;
        }
        let font = (FONT, LABEL_PX)
            .into_font()
            .color(&BLACK)
            .pos(Pos::new(anchor, VPos::Bottom));
        let inset = if raise > 0 { 5 } else { 0 };
        let at_x = if right { xr - inset } else { xl + inset };
        area.draw(&Text::new(text, (at_x, yb - raise), font))?;
    }
    Ok(())
}

fn node_text(p: &SankeyPanel, l: &Layout, i: usize, value_label: &dyn Fn(f64) -> String) -> String {
    let n = &p.nodes[i];
    let t = format!("{} {}", n.label, value_label(l.value[i]));
    if n.note.is_empty() {
        t
    } else {
        format!("{t} {}", n.note)
    }
}
