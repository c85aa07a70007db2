//! Marks the SVG elements that mean something (region fills, infeasible
//! pieces, breakpoint markers, chart bars) with `class` and `data-*`
//! attributes. plotters' SVG backend has no way to set attributes, so the
//! drawing code records, for every polygon and circle it emits, the
//! attributes it should carry, in drawing order; after rendering, the k-th
//! `<polygon` of the document gets the k-th record. The count is checked, so
//! a drawing change that adds an unrecorded polygon fails loudly instead of
//! shifting every tag.

use super::PlotError;

/// Attributes per emitted element, in drawing order.
#[derive(Debug, Default, Clone)]
pub(crate) struct SvgTags {
    polygons: Vec<Option<String>>,
    circles: Vec<Option<String>>,
}

impl SvgTags {
    /// Records one polygon with the given attributes (`None`: untagged).
    pub fn polygon(&mut self, attributes: Option<String>) {
        self.polygons.push(attributes);
    }

    /// Records one circle.
    pub fn circle(&mut self, attributes: Option<String>) {
        self.circles.push(attributes);
    }

    /// Inserts the recorded attributes into the SVG text.
    pub fn apply(&self, svg: &str) -> Result<String, PlotError> {
        let svg = insert(svg, "<polygon ", &self.polygons)?;
        insert(&svg, "<circle ", &self.circles)
    }
}

fn insert(svg: &str, open: &str, tags: &[Option<String>]) -> Result<String, PlotError> {
    let found = svg.matches(open).count();
    if found != tags.len() {
        return Err(PlotError::Render(format!(
            "SVG has {found} `{}` elements but {} were drawn",
            open.trim(),
            tags.len()
        )));
    }
    let mut out = String::with_capacity(svg.len() + tags.len() * 32);
    let mut pieces = svg.split(open);
    out.push_str(pieces.next().unwrap_or(""));
    for (piece, tag) in pieces.zip(tags) {
        out.push_str(open);
        if let Some(attributes) = tag {
            out.push_str(attributes);
            out.push(' ');
        }
        out.push_str(piece);
    }
    Ok(out)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn tags_go_to_elements_in_order() {
        let svg = r#"<svg><polygon fill="a"/><circle r="1"/><polygon fill="b"/></svg>"#;
        let mut tags = SvgTags::default();
        tags.polygon(Some(r#"class="region" data-region="4""#.into()));
        tags.polygon(None);
        tags.circle(Some(r#"class="breakpoint""#.into()));
        let out = tags.apply(svg).unwrap();
        assert_eq!(
            out,
            r#"<svg><polygon class="region" data-region="4" fill="a"/><circle class="breakpoint" r="1"/><polygon fill="b"/></svg>"#
        );
        tags.polygon(None);
        assert!(tags.apply(svg).is_err());
    }
}
