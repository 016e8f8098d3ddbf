//! SVG drawing of a plan: bounds, obstacles, inflated (configuration-space) obstacles, each robot's
//! path in its own colour with start and goal markers, for CA/OCA the central baselines (and, when
//! asked, the candidate detour waypoints), and a legend with each robot's arrival and wait. World
//! y points up; the drawing flips it for SVG's y-down.

use std::fmt::Write;

use super::DrawOptions;
use crate::geometry::{ConfigurationSpace, Point};
use crate::result::{PlanResult, RobotPlan, RobotStatus};
use crate::scenario::{Algorithm, Bounds, Robot, Scenario};

/// Length of the longer side of the map in the drawing, pixels.
const MAP_SIZE_PX: f64 = 900.0;
/// Narrowest drawing, pixels, so that the legend fits beside narrow maps.
const MIN_WIDTH_PX: f64 = 700.0;
const MARGIN_PX: f64 = 16.0;
/// Height of the title band above the map, pixels: the heading's, and no label's.
const HEADER_PX: f64 = 30.0;
/// Height of the legend strip below the map without its robot rows, pixels.
const LEGEND_PX: f64 = 56.0;
/// Height of one row of robots in the legend, pixels.
const LEGEND_ROW_PX: f64 = 16.0;
/// Robots listed in the legend at most (beyond, one line counts the others; every path's tooltip
/// still gives its robot's arrival and wait).
const LEGEND_ROBOT_LIMIT: usize = 60;
/// Space above the baseline of a 12 px bold label, pixels.
const LABEL_ASCENT_PX: f64 = 10.0;
/// Obstacle ids are written on maps with at most this many obstacles (beyond, they clutter).
const OBSTACLE_LABEL_LIMIT: usize = 60;
/// Smallest drawn start/goal marker radius, pixels, for point robots and large maps.
const MIN_MARKER_PX: f64 = 4.0;
/// Rough width of one character of the 12 px legend font, pixels.
const CHARACTER_WIDTH_PX: f64 = 6.5;
/// Rough width of one character of the 12 px bold label font, pixels.
const BOLD_CHARACTER_WIDTH_PX: f64 = 8.0;

const OBSTACLE_FILL: &str = "#a6a6a6";
const OBSTACLE_STROKE: &str = "#6b6b6b";
const INFLATED_STROKE: &str = "#3d3d3d";
const INFLATED_DASH: &str = "6 4";
const BASELINE_DASH: &str = "1.5 3.5";
/// Dash of the path of a robot that fell back to radius-only clearance.
const FALLBACK_DASH: &str = "7 4";

/// The dash attribute (with its leading space) of a robot's path or legend line: [`FALLBACK_DASH`]
/// when it fell back, none otherwise.
fn fallback_dash(fallback: bool) -> String {
    if fallback {
        format!(r#" stroke-dasharray="{FALLBACK_DASH}""#)
    } else {
        String::new()
    }
}

/// Legend caption of a robot that fell back: its path may pass inside the safety outline.
const FALLBACK_NOTE: &str = "fell back to radius-only clearance";

/// Distinct colours for the first robots; later ones step around the hue circle.
const PALETTE: [&str; 9] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#17becf", "#e377c2", "#8c564b", "#bcbd22",
];

/// Draws `result`, planned for `scenario`, as a standalone SVG document. `inflated` are the
/// configuration spaces to outline dashed (see [`super::inflated_obstacles`]); pass none to
/// leave them out. Robots of the result are matched to the scenario's by id.
pub fn plan_svg(
    scenario: &Scenario,
    result: &PlanResult,
    inflated: &[ConfigurationSpace],
    options: &DrawOptions,
) -> String {
    plan_svg_titled(scenario, result, inflated, options, &title_text(result))
}

/// [`plan_svg`] with `title` as its heading (the comparison names its panels itself).
pub(super) fn plan_svg_titled(
    scenario: &Scenario,
    result: &PlanResult,
    inflated: &[ConfigurationSpace],
    options: &DrawOptions,
    title: &str,
) -> String {
    let entries: Vec<LegendEntry> = result.robots.iter().map(LegendEntry::of).collect();
    let frame = Frame::new(scenario.workspace.bounds, &entries);
    let mut svg = String::new();
    let (width, height) = (frame.width(), frame.height());
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#,
        w = number(width),
        h = number(height),
    );
    let _ = writeln!(svg, "<title>{}</title>", escape(title));
    let _ = writeln!(
        svg,
        r#"<rect class="background" x="0" y="0" width="{}" height="{}" fill="white"/>"#,
        number(width),
        number(height)
    );
    let _ = writeln!(
        svg,
        r#"<text class="heading" x="{}" y="{}" font-size="14" font-weight="bold">{}</text>"#,
        number(MARGIN_PX),
        number(HEADER_PX - 10.0),
        escape(title)
    );
    draw_bounds(&mut svg, &frame);
    draw_obstacles(&mut svg, &frame, scenario);
    draw_inflated(&mut svg, &frame, inflated);
    let central = matches!(result.algorithm, Algorithm::Ca | Algorithm::Oca);
    if central {
        draw_baselines(&mut svg, &frame, scenario, result, options.candidates);
    }
    let robots: Vec<Option<&Robot>> = result
        .robots
        .iter()
        .enumerate()
        .map(|(index, plan)| {
            scenario
                .robots
                .iter()
                .find(|robot| robot.id == plan.id)
                .or_else(|| scenario.robots.get(index))
        })
        .collect();
    let mut labels = Labels::new(
        result
            .robots
            .iter()
            .zip(&robots)
            .filter_map(|(plan, robot)| Marks::of(&frame, plan, *robot))
            .flat_map(|marks| [marks.start, marks.goal].map(|(x, y)| marks.around(x, y))),
    );
    for (index, (plan, robot)) in result.robots.iter().zip(&robots).enumerate() {
        draw_robot(&mut svg, &frame, &mut labels, plan, *robot, &robot_colour(index));
    }
    let candidates = central && options.candidates;
    draw_legend(&mut svg, &frame, central, candidates, inflated, &entries);
    svg.push_str("</svg>\n");
    svg
}

/// The colour of the robot at `index` in the result, as an SVG colour.
pub fn robot_colour(index: usize) -> String {
    match PALETTE.get(index) {
        Some(colour) => (*colour).to_owned(),
        None => format!("hsl({:.0}, 70%, 40%)", (index as f64 * 137.508) % 360.0),
    }
}

fn title_text(result: &PlanResult) -> String {
    format!(
        "fleetplan · {} · {} of {} robots planned · total length {:.2} m",
        result.algorithm.name().to_uppercase(),
        result.summary.planned,
        result.robots.len(),
        result.summary.total_length
    )
}

/// Maps world coordinates (metres, y up) to drawing coordinates (pixels, y down).
struct Frame {
    bounds: Bounds,
    /// Pixels per metre.
    scale: f64,
    /// Robots per row of the legend.
    legend_columns: usize,
    /// Rows of robots in the legend (the last may count the robots not listed).
    legend_rows: usize,
}

impl Frame {
    fn new(bounds: Bounds, entries: &[LegendEntry]) -> Self {
        let extent = (bounds.max.x - bounds.min.x).max(bounds.max.y - bounds.min.y);
        let scale = if extent.is_finite() && extent > 0.0 {
            MAP_SIZE_PX / extent
        } else {
            1.0
        };
        let mut frame = Self {
            bounds,
            scale,
            legend_columns: 1,
            legend_rows: 0,
        };
        let listed = entries.len().min(LEGEND_ROBOT_LIMIT);
        let usable = frame.width() - 2.0 * MARGIN_PX;
        frame.legend_columns = ((usable / legend_column_width(entries)).floor() as usize).max(1);
        frame.legend_rows =
            listed.div_ceil(frame.legend_columns) + usize::from(entries.len() > LEGEND_ROBOT_LIMIT);
        frame
    }

    fn x(&self, x: f64) -> f64 {
        MARGIN_PX + (x - self.bounds.min.x) * self.scale
    }

    fn y(&self, y: f64) -> f64 {
        HEADER_PX + (self.bounds.max.y - y) * self.scale
    }

    fn point(&self, point: Point) -> String {
        format!("{},{}", number(self.x(point.x)), number(self.y(point.y)))
    }

    fn map_width(&self) -> f64 {
        (self.bounds.max.x - self.bounds.min.x).max(0.0) * self.scale
    }

    fn map_height(&self) -> f64 {
        (self.bounds.max.y - self.bounds.min.y).max(0.0) * self.scale
    }

    fn width(&self) -> f64 {
        (self.map_width() + 2.0 * MARGIN_PX).max(MIN_WIDTH_PX)
    }

    fn height(&self) -> f64 {
        HEADER_PX + self.map_height() + LEGEND_PX + self.legend_rows as f64 * LEGEND_ROW_PX
    }

    /// Bottom of the map, pixels: labels stay above it, and below [`HEADER_PX`].
    fn map_bottom(&self) -> f64 {
        HEADER_PX + self.map_height()
    }

    /// Top of the legend strip, pixels.
    fn legend_top(&self) -> f64 {
        HEADER_PX + self.map_height() + 12.0
    }
}

fn draw_bounds(svg: &mut String, frame: &Frame) {
    let _ = writeln!(
        svg,
        r##"<rect class="bounds" x="{}" y="{}" width="{}" height="{}" fill="#fbfbf8" stroke="#222" stroke-width="1.5"/>"##,
        number(frame.x(frame.bounds.min.x)),
        number(frame.y(frame.bounds.max.y)),
        number(frame.map_width()),
        number(frame.map_height())
    );
}

fn draw_obstacles(svg: &mut String, frame: &Frame, scenario: &Scenario) {
    let obstacles = &scenario.workspace.obstacles;
    svg.push_str("<g class=\"obstacles\">\n");
    for obstacle in obstacles {
        let points: Vec<String> = obstacle
            .vertices
            .iter()
            .map(|&vertex| frame.point(vertex))
            .collect();
        let _ = writeln!(
            svg,
            r#"<polygon class="obstacle" points="{}" fill="{OBSTACLE_FILL}" stroke="{OBSTACLE_STROKE}" stroke-width="1"><title>{}</title></polygon>"#,
            points.join(" "),
            escape(&obstacle.id)
        );
    }
    if obstacles.len() <= OBSTACLE_LABEL_LIMIT {
        for obstacle in obstacles.iter().filter(|obstacle| !obstacle.vertices.is_empty()) {
            let count = obstacle.vertices.len() as f64;
            let centre_x = obstacle.vertices.iter().map(|vertex| vertex.x).sum::<f64>() / count;
            let centre_y = obstacle.vertices.iter().map(|vertex| vertex.y).sum::<f64>() / count;
            let _ = writeln!(
                svg,
                r##"<text class="obstacle-label" x="{}" y="{}" font-size="10" fill="#333" text-anchor="middle" dominant-baseline="middle">{}</text>"##,
                number(frame.x(centre_x)),
                number(frame.y(centre_y)),
                escape(&obstacle.id)
            );
        }
    }
    svg.push_str("</g>\n");
}

fn draw_inflated(svg: &mut String, frame: &Frame, inflated: &[ConfigurationSpace]) {
    svg.push_str("<g class=\"inflated\">\n");
    for cspace in inflated {
        let mut path = String::new();
        for ring in cspace.rings().iter().filter(|ring| !ring.is_empty()) {
            for (position, &point) in ring.points().iter().enumerate() {
                path.push_str(if position == 0 { "M" } else { " L" });
                path.push_str(&frame.point(point));
            }
            path.push_str(" Z ");
        }
        let _ = writeln!(
            svg,
            r#"<path class="inflated-obstacles" data-inflation="{}" d="{}" fill="none" stroke="{INFLATED_STROKE}" stroke-width="1" stroke-dasharray="{INFLATED_DASH}"/>"#,
            cspace.inflation(),
            path.trim_end()
        );
    }
    svg.push_str("</g>\n");
}

fn draw_baselines(
    svg: &mut String,
    frame: &Frame,
    scenario: &Scenario,
    result: &PlanResult,
    candidates: bool,
) {
    svg.push_str("<g class=\"baselines\">\n");
    for (index, plan) in result.robots.iter().enumerate() {
        let colour = robot_colour(index);
        if let Some(robot) = scenario.robots.iter().find(|robot| robot.id == plan.id) {
            let _ = writeln!(
                svg,
                r#"<line class="baseline" x1="{}" y1="{}" x2="{}" y2="{}" stroke="{colour}" stroke-width="1.2" stroke-dasharray="{BASELINE_DASH}" stroke-linecap="round"/>"#,
                number(frame.x(robot.start.x)),
                number(frame.y(robot.start.y)),
                number(frame.x(robot.goal.x)),
                number(frame.y(robot.goal.y))
            );
        }
        for &candidate in plan.candidate_waypoints.iter().filter(|_| candidates) {
            let _ = writeln!(
                svg,
                r#"<circle class="candidate" cx="{}" cy="{}" r="2.5" fill="{colour}" fill-opacity="0.75"/>"#,
                number(frame.x(candidate.x)),
                number(frame.y(candidate.y))
            );
        }
    }
    svg.push_str("</g>\n");
}

/// Where a robot's start and goal are drawn, pixels, and the half size of their marks.
struct Marks {
    start: (f64, f64),
    goal: (f64, f64),
    half: f64,
}

impl Marks {
    /// The marks of `plan` (its scenario robot's start, goal and radius, else its path's ends);
    /// `None` for a robot with neither.
    fn of(frame: &Frame, plan: &RobotPlan, robot: Option<&Robot>) -> Option<Self> {
        let (start, goal, radius) = match robot {
            Some(robot) => (robot.start, robot.goal, robot.radius),
            None => match (plan.waypoints.first(), plan.waypoints.last()) {
                (Some(&start), Some(&goal)) => (start, goal, 0.0),
                _ => return None,
            },
        };
        Some(Self {
            start: (frame.x(start.x), frame.y(start.y)),
            goal: (frame.x(goal.x), frame.y(goal.y)),
            half: (radius * frame.scale).max(MIN_MARKER_PX),
        })
    }

    /// The box of the mark at (x, y): [left, top, right, bottom], pixels.
    fn around(&self, x: f64, y: f64) -> [f64; 4] {
        [x - self.half, y - self.half, x + self.half, y + self.half]
    }
}

fn draw_robot(
    svg: &mut String,
    frame: &Frame,
    labels: &mut Labels,
    plan: &RobotPlan,
    robot: Option<&Robot>,
    colour: &str,
) {
    let _ = writeln!(
        svg,
        r#"<g class="robot" data-id="{}" data-fallback="{}">"#,
        escape(&plan.id),
        plan.fallback
    );
    let _ = writeln!(svg, "<title>{}</title>", escape(&LegendEntry::of(plan).text));
    if plan.waypoints.len() >= 2 {
        let points: Vec<String> = plan.waypoints.iter().map(|&point| frame.point(point)).collect();
        let dash = fallback_dash(plan.fallback);
        let _ = writeln!(
            svg,
            r#"<polyline class="path" points="{}" fill="none" stroke="{colour}" stroke-width="2.5"{dash} stroke-linejoin="round" stroke-linecap="round"/>"#,
            points.join(" ")
        );
        for &corner in &plan.waypoints[1..plan.waypoints.len() - 1] {
            let _ = writeln!(
                svg,
                r#"<circle class="waypoint" cx="{}" cy="{}" r="2" fill="white" stroke="{colour}" stroke-width="1.2"/>"#,
                number(frame.x(corner.x)),
                number(frame.y(corner.y))
            );
        }
    }
    let Some(marks) = Marks::of(frame, plan, robot) else {
        svg.push_str("</g>\n");
        return;
    };
    let marker = marks.half;
    let ((start_x, start_y), (goal_x, goal_y)) = (marks.start, marks.goal);
    let _ = writeln!(
        svg,
        r#"<circle class="start" cx="{}" cy="{}" r="{}" fill="{colour}" fill-opacity="0.35" stroke="{colour}" stroke-width="1.5"/>"#,
        number(start_x),
        number(start_y),
        number(marker)
    );
    let _ = writeln!(
        svg,
        r#"<rect class="goal" x="{}" y="{}" width="{side}" height="{side}" fill="white" fill-opacity="0.6" stroke="{colour}" stroke-width="1.5"/>"#,
        number(goal_x - marker),
        number(goal_y - marker),
        side = number(2.0 * marker)
    );
    let arm = marker * 0.7;
    let _ = writeln!(
        svg,
        r#"<path class="goal-cross" d="M{},{} L{},{} M{},{} L{},{}" stroke="{colour}" stroke-width="1.5"/>"#,
        number(goal_x - arm),
        number(goal_y - arm),
        number(goal_x + arm),
        number(goal_y + arm),
        number(goal_x - arm),
        number(goal_y + arm),
        number(goal_x + arm),
        number(goal_y - arm)
    );
    let start_label = match plan.status {
        RobotStatus::Planned => plan.id.clone(),
        RobotStatus::Unreachable => format!("{} (unreachable)", plan.id),
        RobotStatus::Failed => format!("{} (failed)", plan.id),
    };
    let offset = marker + 3.0;
    write_label(
        svg,
        frame,
        labels,
        (start_x, start_y),
        offset,
        &start_label,
        colour,
        "start-label",
    );
    write_label(
        svg,
        frame,
        labels,
        (goal_x, goal_y),
        offset,
        &plan.id,
        colour,
        "goal-label",
    );
    svg.push_str("</g>\n");
}

/// A label about `offset` pixels from `anchor` (pixels), at the place [`Labels::place`] picks.
#[allow(clippy::too_many_arguments)]
fn write_label(
    svg: &mut String,
    frame: &Frame,
    labels: &mut Labels,
    anchor: (f64, f64),
    offset: f64,
    text: &str,
    colour: &str,
    class: &str,
) {
    let (x, y) = labels.place(frame, anchor, offset, label_width(text));
    let _ = writeln!(
        svg,
        r#"<text class="{class}" x="{}" y="{}" text-anchor="start" fill="{colour}" font-weight="bold" stroke="white" stroke-width="3" stroke-linejoin="round" paint-order="stroke">{}</text>"#,
        number(x),
        number(y),
        escape(text)
    );
}

/// Estimated width of a label, pixels.
fn label_width(text: &str) -> f64 {
    text.chars().count() as f64 * BOLD_CHARACTER_WIDTH_PX
}

/// The left end and baseline, pixels, of a label `width` pixels wide at `offset` pixels (along
/// both axes) from `anchor`: above and to the right, or to the left when it would leave the
/// drawing, or below when it would enter the title band; then moved inside the drawing
/// ([`keep_inside`]). The first place [`Labels::place`] tries.
fn label_position(frame: &Frame, anchor: (f64, f64), offset: f64, width: f64) -> (f64, f64) {
    let right_edge = frame.width() - MARGIN_PX / 4.0;
    let mut x = anchor.0 + offset;
    if x + width > right_edge {
        x = anchor.0 - offset - width;
    }
    let mut y = anchor.1 - offset;
    if y - LABEL_ASCENT_PX < HEADER_PX {
        y = anchor.1 + offset + LABEL_ASCENT_PX;
    }
    keep_inside(frame, (x, y), width)
}

/// A label's left end and baseline moved inside the drawing's width and between the title band
/// and the map's bottom.
fn keep_inside(frame: &Frame, (x, y): (f64, f64), width: f64) -> (f64, f64) {
    let (left_edge, right_edge) = (MARGIN_PX / 4.0, frame.width() - MARGIN_PX / 4.0);
    let lowest = frame.map_bottom();
    let highest = (HEADER_PX + LABEL_ASCENT_PX).min(lowest);
    (
        x.min(right_edge - width).max(left_edge),
        y.min(lowest).max(highest),
    )
}

/// Pixels a label reaches below its baseline (descenders).
const LABEL_DESCENT_PX: f64 = 3.0;

/// The labels placed so far and the robots' marks, pixels ([left, top, right, bottom]), so that
/// each new label goes where it covers neither.
struct Labels {
    placed: Vec<[f64; 4]>,
    marks: Vec<[f64; 4]>,
}

impl Labels {
    fn new(marks: impl IntoIterator<Item = [f64; 4]>) -> Self {
        Self {
            placed: Vec::new(),
            marks: marks.into_iter().collect(),
        }
    }

    /// The left end and baseline of a label `width` pixels wide for the mark at `anchor`: the
    /// first of eight places about `offset` pixels around it ([`label_position`] first, then the
    /// other corners and sides, each kept inside the drawing) that covers no label placed before
    /// and no other mark; when every place covers something, the one covering least. Greedy, in
    /// drawing order, like most map labelling; the place is recorded.
    fn place(&mut self, frame: &Frame, anchor: (f64, f64), offset: f64, width: f64) -> (f64, f64) {
        let (ax, ay) = anchor;
        let side = offset * std::f64::consts::SQRT_2;
        let half_height = (LABEL_ASCENT_PX - LABEL_DESCENT_PX) / 2.0;
        let places = [
            label_position(frame, anchor, offset, width),
            (ax - offset - width, ay - offset),
            (ax + offset, ay + offset + LABEL_ASCENT_PX),
            (ax - offset - width, ay + offset + LABEL_ASCENT_PX),
            (ax + side, ay + half_height),
            (ax - side - width, ay + half_height),
            (ax - width / 2.0, ay - side - LABEL_DESCENT_PX),
            (ax - width / 2.0, ay + side + LABEL_ASCENT_PX),
        ];
        let others = |mark: &&[f64; 4]| !(mark[0] <= ax && ax <= mark[2] && mark[1] <= ay && ay <= mark[3]);
        let mut best: Option<((f64, f64), [f64; 4], f64)> = None;
        for place in places {
            let (x, y) = keep_inside(frame, place, width);
            let label = [x, y - LABEL_ASCENT_PX, x + width, y + LABEL_DESCENT_PX];
            let covered: f64 = self
                .placed
                .iter()
                .chain(self.marks.iter().filter(others))
                .map(|other| overlap(&label, other))
                .sum();
            if best.is_none_or(|(_, _, least)| covered < least) {
                best = Some(((x, y), label, covered));
            }
            if covered == 0.0 {
                break;
            }
        }
        let (at, label, _) = best.expect("eight places were tried");
        self.placed.push(label);
        at
    }
}

/// Area shared by two boxes [left, top, right, bottom], square pixels.
fn overlap(a: &[f64; 4], b: &[f64; 4]) -> f64 {
    let width = a[2].min(b[2]) - a[0].max(b[0]);
    let height = a[3].min(b[3]) - a[1].max(b[1]);
    if width > 0.0 && height > 0.0 {
        width * height
    } else {
        0.0
    }
}

/// A robot's line in the legend: id, arrival and wait, seconds, or why it has no path.
struct LegendEntry {
    text: String,
    fallback: bool,
}

impl LegendEntry {
    fn of(plan: &RobotPlan) -> Self {
        let mut text = match (plan.status, plan.arrival_time) {
            (RobotStatus::Planned, Some(arrival)) => format!(
                "{} · arrival {:.1} s · wait {:.1} s",
                plan.id,
                arrival,
                plan.wait_time.unwrap_or(0.0)
            ),
            (RobotStatus::Planned, None) => plan.id.clone(),
            (RobotStatus::Unreachable, _) => format!("{} · unreachable", plan.id),
            (RobotStatus::Failed, _) => format!("{} · failed", plan.id),
        };
        if plan.fallback {
            text = format!("{text} · {FALLBACK_NOTE}");
        }
        Self {
            text,
            fallback: plan.fallback,
        }
    }
}

/// Width of one column of robots in the legend, pixels: room for the longest listed entry.
fn legend_column_width(entries: &[LegendEntry]) -> f64 {
    let longest = entries
        .iter()
        .take(LEGEND_ROBOT_LIMIT)
        .map(|entry| entry.text.chars().count())
        .max()
        .unwrap_or(0);
    30.0 + longest as f64 * CHARACTER_WIDTH_PX + 14.0
}

fn draw_legend(
    svg: &mut String,
    frame: &Frame,
    central: bool,
    candidates: bool,
    inflated: &[ConfigurationSpace],
    entries: &[LegendEntry],
) {
    let top = frame.legend_top();
    let middle = top + 8.0;
    let mut x = MARGIN_PX;
    svg.push_str("<g class=\"legend\">\n");

    let _ = writeln!(
        svg,
        r##"<line x1="{}" y1="{m}" x2="{}" y2="{m}" stroke="#444" stroke-width="2.5"/>"##,
        number(x),
        number(x + 24.0),
        m = number(middle)
    );
    x = legend_text(svg, x + 30.0, middle, "path");
    let _ = writeln!(
        svg,
        r##"<circle cx="{}" cy="{}" r="5" fill="#444" fill-opacity="0.35" stroke="#444" stroke-width="1.5"/>"##,
        number(x + 5.0),
        number(middle)
    );
    x = legend_text(svg, x + 16.0, middle, "start");
    let _ = writeln!(
        svg,
        r##"<rect x="{}" y="{}" width="10" height="10" fill="white" stroke="#444" stroke-width="1.5"/>"##,
        number(x),
        number(middle - 5.0)
    );
    x = legend_text(svg, x + 16.0, middle, "goal");
    let _ = writeln!(
        svg,
        r#"<rect x="{}" y="{}" width="14" height="10" fill="{OBSTACLE_FILL}" stroke="{OBSTACLE_STROKE}"/>"#,
        number(x),
        number(middle - 5.0)
    );
    x = legend_text(svg, x + 20.0, middle, "obstacle");
    if !inflated.is_empty() {
        let distances: Vec<String> = inflated
            .iter()
            .map(|cspace| format!("{}", cspace.inflation()))
            .collect();
        let _ = writeln!(
            svg,
            r#"<line x1="{}" y1="{m}" x2="{}" y2="{m}" stroke="{INFLATED_STROKE}" stroke-dasharray="{INFLATED_DASH}"/>"#,
            number(x),
            number(x + 24.0),
            m = number(middle)
        );
        let text = format!("obstacle inflated by {} m", distances.join(", "));
        x = legend_text(svg, x + 30.0, middle, &text);
    }
    if central {
        let _ = writeln!(
            svg,
            r##"<line x1="{}" y1="{m}" x2="{}" y2="{m}" stroke="#444" stroke-width="1.2" stroke-dasharray="{BASELINE_DASH}" stroke-linecap="round"/>"##,
            number(x),
            number(x + 24.0),
            m = number(middle)
        );
        x = legend_text(svg, x + 30.0, middle, "baseline");
    }
    if candidates {
        let _ = writeln!(
            svg,
            r##"<circle cx="{}" cy="{}" r="2.5" fill="#444" fill-opacity="0.75"/>"##,
            number(x + 3.0),
            number(middle)
        );
        legend_text(svg, x + 10.0, middle, "candidate waypoint");
    }
    draw_scale_bar(svg, frame, top + 30.0);
    draw_robot_entries(svg, frame, top + 40.0, entries);
    svg.push_str("</g>\n");
}

/// One line per robot in its colour (dashed when it fell back), in columns from `top` pixels;
/// beyond [`LEGEND_ROBOT_LIMIT`], a last line counts the robots left out.
fn draw_robot_entries(svg: &mut String, frame: &Frame, top: f64, entries: &[LegendEntry]) {
    let column_width = legend_column_width(entries);
    for (index, entry) in entries.iter().take(LEGEND_ROBOT_LIMIT).enumerate() {
        let (row, column) = (index / frame.legend_columns, index % frame.legend_columns);
        let x = MARGIN_PX + column as f64 * column_width;
        let middle = top + (row as f64 + 0.5) * LEGEND_ROW_PX;
        let dash = fallback_dash(entry.fallback);
        let _ = writeln!(
            svg,
            r#"<line x1="{}" y1="{m}" x2="{}" y2="{m}" stroke="{}" stroke-width="2.5"{dash}/>"#,
            number(x),
            number(x + 24.0),
            robot_colour(index),
            m = number(middle)
        );
        let _ = writeln!(
            svg,
            r##"<text class="robot-entry" x="{}" y="{}" fill="#222" dominant-baseline="middle">{}</text>"##,
            number(x + 30.0),
            number(middle),
            escape(&entry.text)
        );
    }
    if entries.len() > LEGEND_ROBOT_LIMIT {
        let row = LEGEND_ROBOT_LIMIT.div_ceil(frame.legend_columns);
        let text = format!(
            "… and {} more robots (each path's tooltip gives its arrival and wait)",
            entries.len() - LEGEND_ROBOT_LIMIT
        );
        legend_text(svg, MARGIN_PX, top + (row as f64 + 0.5) * LEGEND_ROW_PX, &text);
    }
}

/// Writes a legend caption starting at `x` and returns where the next item may start.
fn legend_text(svg: &mut String, x: f64, middle: f64, text: &str) -> f64 {
    let _ = writeln!(
        svg,
        r##"<text x="{}" y="{}" fill="#222" dominant-baseline="middle">{}</text>"##,
        number(x),
        number(middle),
        escape(text)
    );
    x + text.chars().count() as f64 * CHARACTER_WIDTH_PX + 14.0
}

/// A bar of a round length (1, 2 or 5 × 10^k metres) between about 60 and 150 pixels long.
fn draw_scale_bar(svg: &mut String, frame: &Frame, middle: f64) {
    let target_m = 100.0 / frame.scale;
    let magnitude = 10f64.powf(target_m.log10().floor());
    let Some(length_m) = [1.0, 2.0, 5.0, 10.0]
        .into_iter()
        .map(|factor| factor * magnitude)
        .find(|length| length * frame.scale >= 60.0)
    else {
        return;
    };
    if !length_m.is_finite() {
        return;
    }
    let length_px = length_m * frame.scale;
    let _ = writeln!(
        svg,
        r##"<path class="scale-bar" d="M{x0},{top} L{x0},{bottom} L{x1},{bottom} L{x1},{top}" fill="none" stroke="#222" stroke-width="1.5"/>"##,
        x0 = number(MARGIN_PX),
        x1 = number(MARGIN_PX + length_px),
        top = number(middle - 4.0),
        bottom = number(middle + 4.0)
    );
    legend_text(svg, MARGIN_PX + length_px + 8.0, middle, &format!("{length_m} m"));
}

/// A coordinate or length in pixels, with a precision far below what any renderer shows.
fn number(value: f64) -> String {
    let text = format!("{value:.2}");
    let text = text.trim_end_matches('0').trim_end_matches('.');
    if text == "-0" {
        "0".to_owned()
    } else {
        text.to_owned()
    }
}

/// Escapes text for XML content and attribute values.
fn escape(text: &str) -> String {
    let mut escaped = String::with_capacity(text.len());
    for character in text.chars() {
        match character {
            '&' => escaped.push_str("&amp;"),
            '<' => escaped.push_str("&lt;"),
            '>' => escaped.push_str("&gt;"),
            '"' => escaped.push_str("&quot;"),
            '\'' => escaped.push_str("&apos;"),
            other => escaped.push(other),
        }
    }
    escaped
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::geometry::p;
    use crate::geometry::Ring;
    use crate::result::{GraphSize, Summary, TrajectoryPoint};
    use crate::sample_maps::paper_scenario;

    /// A planned robot `id` without a path.
    fn planned(id: &str) -> RobotPlan {
        RobotPlan {
            id: id.to_owned(),
            status: RobotStatus::Planned,
            waypoints: vec![],
            length: 0.0,
            min_clearance: None,
            departure: 0.0,
            arrival_time: Some(0.0),
            wait_time: Some(0.0),
            trajectory: vec![],
            graph: GraphSize::default(),
            refinement_rounds: 0,
            fallback: false,
            candidate_waypoints: vec![],
            reason: None,
            solver: None,
        }
    }

    /// A hand-made result for the paper map: straight-ish paths, one robot unreachable.
    fn sample_result(scenario: &Scenario, algorithm: Algorithm) -> PlanResult {
        let robots: Vec<RobotPlan> = scenario
            .robots
            .iter()
            .enumerate()
            .map(|(index, robot)| {
                let planned = index != 4;
                let middle = p((robot.start.x + robot.goal.x) / 2.0, 8.9);
                RobotPlan {
                    id: robot.id.clone(),
                    status: if planned {
                        RobotStatus::Planned
                    } else {
                        RobotStatus::Unreachable
                    },
                    waypoints: if planned {
                        vec![robot.start, middle, robot.goal]
                    } else {
                        vec![]
                    },
                    length: 10.0,
                    min_clearance: Some(0.3),
                    departure: 0.0,
                    arrival_time: Some(10.0),
                    wait_time: Some(0.0),
                    trajectory: vec![TrajectoryPoint {
                        t: 0.0,
                        x: robot.start.x,
                        y: robot.start.y,
                    }],
                    graph: GraphSize::default(),
                    refinement_rounds: 0,
                    fallback: false,
                    candidate_waypoints: vec![p(5.0, 5.0), p(5.5, 5.0)],
                    reason: None,
                    solver: None,
                }
            })
            .collect();
        PlanResult {
            algorithm,
            robots,
            summary: Summary {
                total_length: 40.0,
                average_length: 10.0,
                planned: 4,
                unreachable: 1,
                ..Summary::default()
            },
            ..PlanResult::default()
        }
    }

    fn inflated_square() -> ConfigurationSpace {
        ConfigurationSpace::from_rings(
            paper_scenario().workspace.bounds,
            0.4,
            vec![Ring::outer(vec![
                p(0.8, 0.8),
                p(2.2, 0.8),
                p(2.2, 2.4),
                p(0.8, 2.4),
            ])],
        )
    }

    #[test]
    fn drawing_contains_every_layer() {
        let scenario = paper_scenario();
        let result = sample_result(&scenario, Algorithm::Oca);
        let options = DrawOptions { candidates: true };
        let svg = plan_svg(&scenario, &result, &[inflated_square()], &options);
        assert!(svg.starts_with("<svg xmlns=\"http://www.w3.org/2000/svg\""));
        assert!(svg.trim_end().ends_with("</svg>"));
        assert_eq!(svg.matches("<polygon class=\"obstacle\"").count(), 13);
        assert_eq!(
            svg.matches("class=\"inflated-obstacles\" data-inflation=\"0.4\"")
                .count(),
            1
        );
        assert!(svg.contains("stroke-dasharray=\"6 4\""));
        assert_eq!(
            svg.matches("<polyline class=\"path\"").count(),
            4,
            "unreachable robot has no path"
        );
        assert_eq!(svg.matches("<circle class=\"start\"").count(), 5);
        assert_eq!(svg.matches("<rect class=\"goal\"").count(), 5);
        assert_eq!(svg.matches("<line class=\"baseline\"").count(), 5);
        assert_eq!(svg.matches("<circle class=\"candidate\"").count(), 10);
        assert!(svg.contains("R5 (unreachable)"));
        assert!(svg.contains(&format!("stroke=\"{}\"", PALETTE[0])));
        assert!(svg.contains(&format!("stroke=\"{}\"", PALETTE[3])));
        assert!(svg.contains("obstacle inflated by 0.4 m"));
        assert!(svg.contains("class=\"scale-bar\""));
    }

    #[test]
    fn mrpp_drawing_has_no_baselines_or_candidates() {
        let scenario = paper_scenario();
        let result = sample_result(&scenario, Algorithm::Mrpp);
        let options = DrawOptions { candidates: true };
        let svg = plan_svg(&scenario, &result, &[], &options);
        assert!(!svg.contains("class=\"baseline\""));
        assert!(!svg.contains("class=\"candidate\""));
        assert!(!svg.contains("obstacle inflated by"));
    }

    #[test]
    fn y_axis_points_up() {
        let scenario = paper_scenario();
        let frame = Frame::new(scenario.workspace.bounds, &[]);
        assert_eq!(frame.y(9.0), HEADER_PX);
        assert_eq!(frame.y(0.0), HEADER_PX + MAP_SIZE_PX * 0.9);
        assert_eq!(frame.x(0.0), MARGIN_PX);
        assert_eq!(frame.x(10.0), MARGIN_PX + MAP_SIZE_PX);
    }

    #[test]
    fn text_is_escaped_and_many_robots_get_distinct_colours() {
        let mut scenario = paper_scenario();
        scenario.robots[0].id = "<R&1>".to_owned();
        let result = sample_result(&scenario, Algorithm::Mrpp);
        let svg = plan_svg(&scenario, &result, &[], &DrawOptions::default());
        assert!(svg.contains("&lt;R&amp;1&gt;"));
        assert!(!svg.contains("<R&1>"));
        let colours: std::collections::HashSet<String> = (0..40).map(robot_colour).collect();
        assert_eq!(colours.len(), 40);
    }

    /// The value of attribute `name` in `element` (the text of one start tag).
    fn attribute(element: &str, name: &str) -> Option<f64> {
        let marker = format!(" {name}=\"");
        let start = element.find(&marker)? + marker.len();
        let length = element[start..].find('"')?;
        element[start..start + length].parse().ok()
    }

    /// Every start and goal label of `svg`: its left end and baseline, pixels, and its text.
    fn labels(svg: &str) -> Vec<(f64, f64, String)> {
        svg.lines()
            .filter(|line| {
                line.starts_with("<text class=\"start-label\"")
                    || line.starts_with("<text class=\"goal-label\"")
            })
            .map(|line| {
                let text = &line[line.find('>').unwrap() + 1..line.rfind("</text>").unwrap()];
                (
                    attribute(line, "x").unwrap(),
                    attribute(line, "y").unwrap(),
                    text.to_owned(),
                )
            })
            .collect()
    }

    /// Asserts that every label of `svg`, drawn for `scenario`, lies inside the drawing, below
    /// the title band and above the legend.
    fn assert_labels_inside(scenario: &Scenario, svg: &str, expected: usize) {
        let frame = Frame::new(scenario.workspace.bounds, &[]);
        let root = &svg[..svg.find('>').unwrap()];
        let width = attribute(root, "width").unwrap();
        let found = labels(svg);
        assert_eq!(found.len(), expected);
        for (x, y, text) in found {
            let right = x + label_width(&text);
            assert!(
                x >= 0.0 && right <= width,
                "{text}: x {x}..{right} outside 0..{width}"
            );
            assert!(
                y - LABEL_ASCENT_PX >= HEADER_PX,
                "{text}: top {} in the title band (0..{HEADER_PX})",
                y - LABEL_ASCENT_PX
            );
            assert!(y <= frame.map_bottom(), "{text}: baseline {y} below the map");
        }
    }

    #[test]
    fn labels_stay_inside_the_frame_and_below_the_title() {
        let scenario = paper_scenario();
        let r4 = scenario.robots.iter().find(|robot| robot.id == "R4").unwrap();
        let frame = Frame::new(scenario.workspace.bounds, &[]);
        assert!(
            frame.y(r4.goal.y) - (r4.radius * frame.scale + 3.0) - LABEL_ASCENT_PX < HEADER_PX,
            "R4's goal is near the top: a label above it would cross the title"
        );
        let svg = plan_svg(
            &scenario,
            &sample_result(&scenario, Algorithm::Oca),
            &[],
            &DrawOptions::default(),
        );
        assert_labels_inside(&scenario, &svg, 10);

        let warehouse = crate::sample_maps::warehouse_scenario(25, 20, 8);
        let result = PlanResult {
            robots: warehouse
                .robots
                .iter()
                .map(|robot| RobotPlan {
                    waypoints: vec![robot.start, robot.goal],
                    arrival_time: Some(30.0),
                    wait_time: Some(1.5),
                    ..planned(&robot.id)
                })
                .collect(),
            ..PlanResult::default()
        };
        let svg = plan_svg(&warehouse, &result, &[], &DrawOptions::default());
        assert_labels_inside(&warehouse, &svg, 16);
        assert!(svg.contains(">AMR-05</text>"));
    }

    #[test]
    fn labels_of_crowded_robots_do_not_cover_one_another() {
        let mut scenario = paper_scenario();
        std::sync::Arc::make_mut(&mut scenario.workspace)
            .obstacles
            .clear();
        // Starts 40 px apart: less than a label's width (48 px), more than two marks.
        let spacing = 40.0 / Frame::new(scenario.workspace.bounds, &[]).scale;
        scenario.robots = (0..6)
            .map(|i| Robot {
                id: format!("AMR-{:02}", i + 1),
                start: Point::new(3.0 + spacing * (i % 3) as f64, 4.0 + spacing * (i / 3) as f64),
                goal: Point::new(9.0, 1.0 + i as f64),
                radius: 0.2,
                speed: 1.0,
                departure: 0.0,
            })
            .collect();
        let result = PlanResult {
            robots: scenario
                .robots
                .iter()
                .map(|robot| RobotPlan {
                    waypoints: vec![robot.start, robot.goal],
                    ..planned(&robot.id)
                })
                .collect(),
            ..PlanResult::default()
        };
        let svg = plan_svg(&scenario, &result, &[], &DrawOptions::default());
        assert_labels_inside(&scenario, &svg, 12);
        let boxes: Vec<(String, [f64; 4])> = labels(&svg)
            .into_iter()
            .map(|(x, y, text)| {
                let width = label_width(&text);
                (text, [x, y - LABEL_ASCENT_PX, x + width, y + LABEL_DESCENT_PX])
            })
            .collect();
        for (i, (a, p)) in boxes.iter().enumerate() {
            for (b, q) in &boxes[i + 1..] {
                assert_eq!(overlap(p, q), 0.0, "labels {a} {p:?} and {b} {q:?} overlap");
            }
        }
    }

    #[test]
    fn labels_at_corners_are_moved_inside() {
        let frame = Frame::new(paper_scenario().workspace.bounds, &[]);
        let width = label_width("R5 (unreachable)");
        let (x, y) = label_position(&frame, (frame.width() - 1.0, HEADER_PX), 8.0, width);
        assert!(
            x + width <= frame.width() && y - LABEL_ASCENT_PX >= HEADER_PX,
            "{x} {y}"
        );
        let (x, y) = label_position(&frame, (0.0, frame.map_bottom()), 8.0, width);
        assert!(x >= 0.0 && y <= frame.map_bottom(), "{x} {y}");
    }

    #[test]
    fn candidates_are_drawn_only_when_asked() {
        let scenario = paper_scenario();
        let result = sample_result(&scenario, Algorithm::Oca);
        let plain = plan_svg(&scenario, &result, &[], &DrawOptions::default());
        assert!(!plain.contains("class=\"candidate\""));
        assert!(!plain.contains("candidate waypoint"));
        assert_eq!(plain.matches("<line class=\"baseline\"").count(), 5);
        let shown = plan_svg(&scenario, &result, &[], &DrawOptions { candidates: true });
        assert_eq!(shown.matches("<circle class=\"candidate\"").count(), 10);
        assert!(shown.contains(">candidate waypoint</text>"));
    }

    #[test]
    fn legend_gives_each_robots_arrival_and_wait() {
        let scenario = paper_scenario();
        let mut result = sample_result(&scenario, Algorithm::Oca);
        result.robots[2].arrival_time = Some(12.502);
        result.robots[2].wait_time = Some(2.494);
        let svg = plan_svg(&scenario, &result, &[], &DrawOptions::default());
        let entries: Vec<&str> = svg
            .lines()
            .filter(|line| line.starts_with("<text class=\"robot-entry\""))
            .collect();
        assert_eq!(entries.len(), 5, "{svg}");
        assert!(
            entries[0].ends_with(">R1 · arrival 10.0 s · wait 0.0 s</text>"),
            "{}",
            entries[0]
        );
        assert!(
            entries[2].ends_with(">R3 · arrival 12.5 s · wait 2.5 s</text>"),
            "{}",
            entries[2]
        );
        assert!(entries[4].ends_with(">R5 · unreachable</text>"), "{}", entries[4]);
        let root = &svg[..svg.find('>').unwrap()];
        let height = attribute(root, "height").unwrap();
        for entry in entries {
            assert!(attribute(entry, "y").unwrap() < height, "{entry} below {height}");
        }
    }

    #[test]
    fn fallen_back_robots_are_dashed_and_say_so() {
        let scenario = paper_scenario();
        let mut result = sample_result(&scenario, Algorithm::Oca);
        result.robots[1].fallback = true;
        let svg = plan_svg(&scenario, &result, &[], &DrawOptions::default());
        let dashed: Vec<&str> = svg
            .lines()
            .filter(|line| line.starts_with("<polyline class=\"path\"") && line.contains(FALLBACK_DASH))
            .collect();
        assert_eq!(dashed.len(), 1);
        assert!(dashed[0].contains(&format!("stroke=\"{}\"", PALETTE[1])));
        assert!(svg.contains("data-id=\"R2\" data-fallback=\"true\""));
        assert!(svg.contains(">R2 · arrival 10.0 s · wait 0.0 s · fell back to radius-only clearance</text>"));
        assert_eq!(
            svg.matches(FALLBACK_NOTE).count(),
            2,
            "legend entry and the path's tooltip"
        );
    }

    #[test]
    fn long_fleets_are_counted_not_listed() {
        let scenario = crate::sample_maps::warehouse_scenario(25, 20, 80);
        let result = PlanResult {
            robots: scenario.robots.iter().map(|robot| planned(&robot.id)).collect(),
            ..PlanResult::default()
        };
        let svg = plan_svg(&scenario, &result, &[], &DrawOptions::default());
        assert_eq!(
            svg.matches("<text class=\"robot-entry\"").count(),
            LEGEND_ROBOT_LIMIT
        );
        assert!(svg.contains("… and 20 more robots"));
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(number(1.0), "1");
        assert_eq!(number(1.256), "1.26");
        assert_eq!(number(-0.001), "0");
        assert_eq!(number(30.5), "30.5");
    }
}
