//! The view options shared by `tetvis sort` and `tetvis sort-check`.

use tetvis::sort::{Direction, View};

/// Parses "X,Y,Z" into three finite numbers.
///
/// # Errors
/// A message naming what is wrong with the text.
pub fn parse_vec3(s: &str) -> Result<[f64; 3], String> {
    let parts: Vec<&str> = s.split(',').map(str::trim).collect();
    if parts.len() != 3 {
        return Err(format!(
            "expected three numbers X,Y,Z, got {} in '{s}'",
            parts.len()
        ));
    }
    let mut v = [0.0; 3];
    for (k, p) in parts.iter().enumerate() {
        let x: f64 = p
            .parse()
            .map_err(|_| format!("'{p}' in '{s}' is not a number"))?;
        if !x.is_finite() {
            return Err(format!("'{p}' in '{s}' is not finite"));
        }
        v[k] = x;
    }
    Ok(v)
}

/// Where the viewer is, and which end of the order is drawn first.
#[derive(clap::Args, Debug, Clone)]
pub struct ViewArgs {
    /// Perspective view from this eye position (it may be inside the mesh).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true,
          required_unless_present = "direction", conflicts_with = "direction")]
    pub eye: Option<[f64; 3]>,
    /// Orthographic view along this direction (from the viewer into the scene).
    #[arg(long, value_name = "X,Y,Z", value_parser = parse_vec3, allow_hyphen_values = true)]
    pub direction: Option<[f64; 3]>,
    /// The order is front to back (nearest cell first) instead of back to front.
    #[arg(long)]
    pub front_to_back: bool,
}

impl ViewArgs {
    /// The view (validated by the sorter or verifier that uses it).
    #[must_use]
    pub fn view(&self) -> View {
        match (self.eye, self.direction) {
            (Some(eye), _) => View::Perspective { eye },
            (None, Some(direction)) => View::Orthographic { direction },
            // clap requires one of the two.
            (None, None) => View::Orthographic {
                direction: [0.0, 0.0, -1.0],
            },
        }
    }

    /// The drawing direction.
    #[must_use]
    pub fn direction(&self) -> Direction {
        if self.front_to_back {
            Direction::FrontToBack
        } else {
            Direction::BackToFront
        }
    }

    /// The view as JSON.
    #[must_use]
    pub fn json(&self) -> serde_json::Value {
        match self.view() {
            View::Perspective { eye } => serde_json::json!({"eye": eye}),
            View::Orthographic { direction } => serde_json::json!({"direction": direction}),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn vectors_parse_and_errors_name_the_part() {
        assert_eq!(parse_vec3("1,-2.5, 3e2"), Ok([1.0, -2.5, 300.0]));
        assert!(parse_vec3("1,2").is_err_and(|e| e.contains("three numbers")));
        assert!(parse_vec3("1,x,3").is_err_and(|e| e.contains("'x'")));
        assert!(parse_vec3("1,inf,3").is_err_and(|e| e.contains("not finite")));
    }
}
