//! SVG drawing of a comparison: the MRPP, CA and OCA plans of one scenario side by side, each a
//! plan drawing nested as a panel in one parent `<svg>`, headed by one title naming the planner,
//! its average path length and makespan.

use std::fmt::Write;

use super::svg::plan_svg_titled;
use super::{inflated_obstacles, DrawOptions};
use crate::comparison::{Comparison, PerAlgorithm};
use crate::error::PlanError;
use crate::geometry::ConfigurationSpace;
use crate::scenario::{Algorithm, Scenario};

/// Gap between neighbouring panels and around them, pixels.
const GAP_PX: f64 = 16.0;

/// Draws the three plans of `comparison`, made for `scenario`, side by side as one standalone SVG
/// document. `inflated` are each algorithm's configuration spaces to outline dashed (see
/// [`inflated_obstacles_per_algorithm`]).
pub fn comparison_svg(
    scenario: &Scenario,
    comparison: &Comparison,
    inflated: &PerAlgorithm<Vec<ConfigurationSpace>>,
    options: &DrawOptions,
) -> String {
    let panels: Vec<(Algorithm, String)> = Algorithm::ALL
        .into_iter()
        .map(|algorithm| {
            let drawing = plan_svg_titled(
                scenario,
                comparison.results.get(algorithm),
                inflated.get(algorithm),
                options,
                &panel_title(comparison, algorithm),
            );
            (algorithm, drawing)
        })
        .collect();
    let sizes: Vec<(f64, f64)> = panels
        .iter()
        .map(|(_, drawing)| drawing_size(drawing).unwrap_or_default())
        .collect();
    let width = GAP_PX + sizes.iter().map(|(width, _)| width + GAP_PX).sum::<f64>();
    let height = GAP_PX + sizes.iter().map(|(_, height)| *height).fold(0.0, f64::max) + GAP_PX;

    let mut svg = String::new();
    let _ = writeln!(
        svg,
        r#"<svg xmlns="http://www.w3.org/2000/svg" width="{w}" height="{h}" viewBox="0 0 {w} {h}" font-family="sans-serif" font-size="12">"#,
        w = number(width),
        h = number(height),
    );
    let _ = writeln!(svg, "<title>fleetplan comparison · MRPP, CA and OCA</title>");
    let _ = writeln!(
        svg,
        r#"<rect class="background" x="0" y="0" width="{}" height="{}" fill="white"/>"#,
        number(width),
        number(height)
    );
    let mut left = GAP_PX;
    for ((algorithm, drawing), (panel_width, _)) in panels.iter().zip(&sizes) {
        svg.push_str(&nested(drawing, *algorithm, left, GAP_PX));
        left += panel_width + GAP_PX;
    }
    svg.push_str("</svg>\n");
    svg
}

/// The drawing of `comparison`, made for `scenario`, with each algorithm's inflated obstacles:
/// what `fleetplan compare --svg` writes and `POST /v1/compare` answers for
/// `Accept: image/svg+xml`.
pub fn comparison_drawing(
    scenario: &Scenario,
    comparison: &Comparison,
    options: &DrawOptions,
) -> Result<String, PlanError> {
    let inflated = inflated_obstacles_per_algorithm(scenario)?;
    Ok(comparison_svg(scenario, comparison, &inflated, options))
}

/// [`inflated_obstacles`] of each algorithm, for [`comparison_svg`].
pub fn inflated_obstacles_per_algorithm(
    scenario: &Scenario,
) -> Result<PerAlgorithm<Vec<ConfigurationSpace>>, PlanError> {
    Ok(PerAlgorithm {
        mrpp: inflated_obstacles(scenario, Algorithm::Mrpp)?,
        ca: inflated_obstacles(scenario, Algorithm::Ca)?,
        oca: inflated_obstacles(scenario, Algorithm::Oca)?,
    })
}

/// The heading of `algorithm`'s panel: its name, average path length and makespan.
fn panel_title(comparison: &Comparison, algorithm: Algorithm) -> String {
    format!(
        "{} · average length {:.2} m · makespan {:.2} s",
        algorithm.name().to_uppercase(),
        comparison.average_length.get(algorithm),
        comparison.makespan.get(algorithm)
    )
}

/// `drawing`, a standalone SVG document, as a panel placed at (`x`, `y`) pixels of its parent.
fn nested(drawing: &str, algorithm: Algorithm, x: f64, y: f64) -> String {
    let attributes = format!(
        r#"<svg class="panel" data-algorithm="{}" x="{}" y="{}" "#,
        algorithm.name(),
        number(x),
        number(y)
    );
    match drawing.strip_prefix("<svg ") {
        Some(rest) => attributes + rest,
        None => drawing.to_owned(),
    }
}

/// The `width` and `height` attributes, pixels, of the root element of an SVG document.
fn drawing_size(drawing: &str) -> Option<(f64, f64)> {
    let root = &drawing[..drawing.find('>')?];
    Some((attribute(root, "width")?, attribute(root, "height")?))
}

fn attribute(element: &str, name: &str) -> Option<f64> {
    let marker = format!(" {name}=\"");
    let start = element.find(&marker)? + marker.len();
    let length = element[start..].find('"')?;
    element[start..start + length].parse().ok()
}

/// A coordinate or length in pixels, to 0.01 px.
fn number(value: f64) -> String {
    let text = format!("{value:.2}");
    text.trim_end_matches('0').trim_end_matches('.').to_owned()
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::comparison::comparison_of;
    use crate::result::PlanResult;
    use crate::sample_maps::paper_scenario;

    #[test]
    fn three_panels_side_by_side_with_one_title_each() {
        let scenario = paper_scenario();
        let results = PerAlgorithm::from_fn(|algorithm| PlanResult {
            algorithm,
            ..PlanResult::default()
        });
        let comparison = comparison_of(&scenario, results, 0.0);
        let options = DrawOptions::default();
        let svg = comparison_svg(&scenario, &comparison, &PerAlgorithm::default(), &options);
        assert!(svg.starts_with("<svg xmlns"));
        assert_eq!(svg.matches("<svg class=\"panel\"").count(), 3);
        assert_eq!(
            svg.matches("<text class=\"heading\"").count(),
            3,
            "one visible title per panel"
        );
        assert!(svg.contains("data-algorithm=\"oca\""));
        assert!(svg.contains(">CA · average length 0.00 m · makespan 0.00 s</text>"));
        assert!(
            !svg.contains("robots planned"),
            "the plan drawing's own title is replaced"
        );
        assert_eq!(svg.matches("</svg>").count(), 4);

        let panel = super::super::plan_svg(&scenario, &comparison.results.mrpp, &[], &options);
        let panel_width = drawing_size(&panel).unwrap().0;
        let (width, _) = drawing_size(&svg).unwrap();
        assert!((width - (3.0 * panel_width + 4.0 * GAP_PX)).abs() < 0.02);
        let second_panel = format!(
            "x=\"{}\" y=\"{}\"",
            number(2.0 * GAP_PX + panel_width),
            number(GAP_PX)
        );
        assert!(svg.contains(&second_panel), "{second_panel}");
    }

    #[test]
    fn reads_the_root_size() {
        let drawing =
            r#"<svg xmlns="http://www.w3.org/2000/svg" width="932" height="842.5" viewBox="0 0 932 842.5">"#;
        assert_eq!(drawing_size(drawing), Some((932.0, 842.5)));
        assert_eq!(drawing_size("<svg>"), None);
    }
}
