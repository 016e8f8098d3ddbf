//! SVG drawing of a plan: bounds, obstacles, inflated (configuration-space) obstacles, each robot's
//! path in its own colour with start and goal markers, and for CA/OCA the central baselines and
//! the candidate detour waypoints. World y points up; the drawing flips it for SVG's y-down.

use std::fmt::Write;

use crate::geometry::{ConfigurationSpace, Point};
use crate::result::{PlanResult, RobotPlan, RobotStatus};
use crate::scenario::{Algorithm, Bounds, Robot, Scenario};

/// Length of the longer side of the map in the drawing, pixels.
const MAP_SIZE_PX: f64 = 900.0;
/// Narrowest drawing, pixels, so that the legend fits beside narrow maps.
const MIN_WIDTH_PX: f64 = 700.0;
const MARGIN_PX: f64 = 16.0;
/// Height of the title strip above the map, pixels.
const HEADER_PX: f64 = 30.0;
/// Height of the legend strip below the map, pixels.
const LEGEND_PX: f64 = 56.0;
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

/// Distinct colours for the first robots; later ones step around the hue circle.
const PALETTE: [&str; 9] = [
    "#1f77b4", "#d62728", "#2ca02c", "#ff7f0e", "#9467bd", "#17becf", "#e377c2", "#8c564b", "#bcbd22",
];

/// Draws `result`, planned for `scenario`, as a standalone SVG document. `inflated` are the
/// configuration spaces to outline dashed (see [`super::inflated_obstacles`]); pass none to
/// leave them out. Robots of the result are matched to the scenario's by id.
pub fn plan_svg(scenario: &Scenario, result: &PlanResult, inflated: &[ConfigurationSpace]) -> String {
    let frame = Frame::new(scenario.workspace.bounds);
    let mut svg = String::new();
    let (width, height) = (frame.width(), frame.height());
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#,
        w = number(width),
        h = number(height),
    );
    let title = title_text(result);
    let _ = writeln!(svg, "<title>{}</title>", escape(&title));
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
        escape(&title)
    );
    draw_bounds(&mut svg, &frame);
    draw_obstacles(&mut svg, &frame, scenario);
    draw_inflated(&mut svg, &frame, inflated);
    let central = matches!(result.algorithm, Algorithm::Ca | Algorithm::Oca);
    if central {
        draw_baselines(&mut svg, &frame, scenario, result);
    }
    for (index, plan) in result.robots.iter().enumerate() {
        let robot = scenario
            .robots
            .iter()
            .find(|robot| robot.id == plan.id)
            .or_else(|| scenario.robots.get(index));
        draw_robot(&mut svg, &frame, plan, robot, &robot_colour(index));
    }
    draw_legend(&mut svg, &frame, central, inflated);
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
}

impl Frame {
    fn new(bounds: Bounds) -> Self {
        let extent = (bounds.max.x - bounds.min.x).max(bounds.max.y - bounds.min.y);
        let scale = if extent.is_finite() && extent > 0.0 {
            MAP_SIZE_PX / extent
        } else {
            1.0
        };
        Self { bounds, scale }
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
        HEADER_PX + self.map_height() + LEGEND_PX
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

fn draw_baselines(svg: &mut String, frame: &Frame, scenario: &Scenario, result: &PlanResult) {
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
        for &candidate in &plan.candidate_waypoints {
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

fn draw_robot(svg: &mut String, frame: &Frame, plan: &RobotPlan, robot: Option<&Robot>, colour: &str) {
    let _ = writeln!(svg, r#"<g class="robot" data-id="{}">"#, escape(&plan.id));
    if plan.waypoints.len() >= 2 {
        let points: Vec<String> = plan.waypoints.iter().map(|&point| frame.point(point)).collect();
        let _ = writeln!(
            svg,
            r#"<polyline class="path" points="{}" fill="none" stroke="{colour}" stroke-width="2.5" stroke-linejoin="round" stroke-linecap="round"/>"#,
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
    let (start, goal, radius) = match robot {
        Some(robot) => (robot.start, robot.goal, robot.radius),
        None => match (plan.waypoints.first(), plan.waypoints.last()) {
            (Some(&start), Some(&goal)) => (start, goal, 0.0),
            _ => {
                svg.push_str("</g>\n");
                return;
            }
        },
    };
    let marker = (radius * frame.scale).max(MIN_MARKER_PX);
    let (start_x, start_y) = (frame.x(start.x), frame.y(start.y));
    let (goal_x, goal_y) = (frame.x(goal.x), frame.y(goal.y));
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
    let right_edge = frame.width() - MARGIN_PX / 2.0;
    let start_anchor = (start_x, start_y);
    write_label(
        svg,
        start_anchor,
        offset,
        right_edge,
        &start_label,
        colour,
        "start-label",
    );
    write_label(
        svg,
        (goal_x, goal_y),
        offset,
        right_edge,
        &plan.id,
        colour,
        "goal-label",
    );
    svg.push_str("</g>\n");
}

/// A label above and to the right of `anchor` (pixels), or to its left when it would pass
/// `right_edge`; `offset` is the distance from the anchor along both axes, pixels.
fn write_label(
    svg: &mut String,
    anchor: (f64, f64),
    offset: f64,
    right_edge: f64,
    text: &str,
    colour: &str,
    class: &str,
) {
    let width = text.chars().count() as f64 * BOLD_CHARACTER_WIDTH_PX;
    let (x, text_anchor) = if anchor.0 + offset + width > right_edge {
        (anchor.0 - offset, "end")
    } else {
        (anchor.0 + offset, "start")
    };
    let _ = writeln!(
        svg,
        r#"<text class="{class}" x="{}" y="{}" text-anchor="{text_anchor}" fill="{colour}" font-weight="bold" stroke="white" stroke-width="3" stroke-linejoin="round" paint-order="stroke">{}</text>"#,
        number(x),
        number(anchor.1 - offset),
        escape(text)
    );
}

fn draw_legend(svg: &mut String, frame: &Frame, central: bool, inflated: &[ConfigurationSpace]) {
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
        let _ = writeln!(
            svg,
            r##"<circle cx="{}" cy="{}" r="2.5" fill="#444" fill-opacity="0.75"/>"##,
            number(x + 3.0),
            number(middle)
        );
        legend_text(svg, x + 10.0, middle, "candidate waypoint");
    }
    draw_scale_bar(svg, frame, top + 30.0);
    svg.push_str("</g>\n");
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
    use crate::geometry::Ring;
    use crate::result::{GraphSize, Summary, TrajectoryPoint};
    use crate::sample_maps::paper_scenario;

    fn p(x: f64, y: f64) -> Point {
        Point::new(x, y)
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
        let svg = plan_svg(&scenario, &result, &[inflated_square()]);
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
        let svg = plan_svg(&scenario, &result, &[]);
        assert!(!svg.contains("class=\"baseline\""));
        assert!(!svg.contains("class=\"candidate\""));
        assert!(!svg.contains("obstacle inflated by"));
    }

    #[test]
    fn y_axis_points_up() {
        let scenario = paper_scenario();
        let frame = Frame::new(scenario.workspace.bounds);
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
        let svg = plan_svg(&scenario, &result, &[]);
        assert!(svg.contains("&lt;R&amp;1&gt;"));
        assert!(!svg.contains("<R&1>"));
        let colours: std::collections::HashSet<String> = (0..40).map(robot_colour).collect();
        assert_eq!(colours.len(), 40);
    }

    #[test]
    fn numbers_are_short() {
        assert_eq!(number(1.0), "1");
        assert_eq!(number(1.256), "1.26");
        assert_eq!(number(-0.001), "0");
        assert_eq!(number(30.5), "30.5");
    }
}
