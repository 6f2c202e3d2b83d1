//! A small builder for MJCF text: the robot and scene layers assemble models as element trees and
//! print them, rather than pasting strings, so that attributes are always quoted and escaped.

use std::fmt::Write;

use nalgebra::Vector3;

/// One XML element with attributes in insertion order.
#[derive(Debug, Clone, PartialEq, Default)]
pub struct Element {
    pub tag: String,
    pub attributes: Vec<(String, String)>,
    pub children: Vec<Element>,
}

impl Element {
    pub fn new(tag: &str) -> Element {
        Element {
            tag: tag.to_string(),
            ..Element::default()
        }
    }

    /// Adds an attribute (builder style).
    pub fn attr(mut self, name: &str, value: impl ToString) -> Element {
        self.attributes.push((name.to_string(), value.to_string()));
        self
    }

    /// Adds a numeric vector attribute, such as `pos` or `size`.
    pub fn vector(self, name: &str, values: &[f64]) -> Element {
        self.attr(name, numbers(values))
    }

    pub fn child(mut self, child: Element) -> Element {
        self.children.push(child);
        self
    }

    pub fn push(&mut self, child: Element) {
        self.children.push(child);
    }

    /// The value of attribute `name`, if set.
    pub fn get(&self, name: &str) -> Option<&str> {
        self.attributes
            .iter()
            .find(|(n, _)| n == name)
            .map(|(_, v)| v.as_str())
    }

    /// The element and its children as indented XML.
    pub fn to_xml(&self) -> String {
        let mut out = String::new();
        self.write(&mut out, 0);
        out
    }

    fn write(&self, out: &mut String, depth: usize) {
        let indent = "  ".repeat(depth);
        let _ = write!(out, "{indent}<{}", self.tag);
        for (name, value) in &self.attributes {
            let _ = write!(out, " {name}=\"{}\"", escape(value));
        }
        if self.children.is_empty() {
            out.push_str("/>\n");
            return;
        }
        out.push_str(">\n");
        for child in &self.children {
            child.write(out, depth + 1);
        }
        let _ = writeln!(out, "{indent}</{}>", self.tag);
    }
}

/// Numbers separated by spaces, with up to 6 decimals and no trailing zeros.
pub fn numbers(values: &[f64]) -> String {
    values
        .iter()
        .map(|v| {
            let s = format!("{v:.6}");
            let s = s.trim_end_matches('0').trim_end_matches('.');
            if s == "-0" {
                "0".to_string()
            } else {
                s.to_string()
            }
        })
        .collect::<Vec<_>>()
        .join(" ")
}

fn escape(value: &str) -> String {
    value
        .replace('&', "&amp;")
        .replace('"', "&quot;")
        .replace('<', "&lt;")
        .replace('>', "&gt;")
}

/// MJCF `xyaxes` for a camera looking along `forward` with `up` as its picture's up direction.
/// (A MuJoCo camera looks along its −z, where z = x × y.)
pub fn camera_xyaxes(forward: Vector3<f64>, up: Vector3<f64>) -> Result<[f64; 6], &'static str> {
    let f = forward
        .try_normalize(1e-9)
        .ok_or("zero viewing direction")?;
    let x = f
        .cross(&up)
        .try_normalize(1e-9)
        .ok_or("up is parallel to the viewing direction")?;
    let y = x.cross(&f);
    Ok([x.x, x.y, x.z, y.x, y.y, y.z])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn camera_axes_look_where_asked() {
        let [x0, x1, x2, y0, y1, y2] = camera_xyaxes(Vector3::x(), Vector3::z()).unwrap();
        let x = Vector3::new(x0, x1, x2);
        let y = Vector3::new(y0, y1, y2);
        assert!((x - Vector3::new(0.0, -1.0, 0.0)).norm() < 1e-12);
        assert!((y - Vector3::z()).norm() < 1e-12);
        assert!(
            (-x.cross(&y) - Vector3::x()).norm() < 1e-12,
            "looks along −z = forward"
        );
        assert!(camera_xyaxes(Vector3::z(), Vector3::z()).is_err());
    }

    #[test]
    fn prints_escaped_compact_xml() {
        let xml = Element::new("body")
            .attr("name", "a\"b")
            .vector("pos", &[1.0, -0.0, 0.1234567])
            .child(Element::new("geom"))
            .to_xml();
        assert_eq!(
            xml,
            "<body name=\"a&quot;b\" pos=\"1 0 0.123457\">\n  <geom/>\n</body>\n"
        );
    }
}
