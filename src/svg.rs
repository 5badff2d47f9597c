//! A minimal SVG writer for sortie's figures.
//!
//! Hand-written rather than plotters: plotters lays out text through font-kit (system fonts
//! via fontconfig/freetype) or an embedded TTF, and sortie's figures should come out the same
//! on every machine with no font set-up. The figures need only lines, shapes and text.

use std::fmt::Write as _;

/// An SVG document being drawn, in pixel coordinates (y down).
pub struct Svg {
    width: f64,
    height: f64,
    body: String,
}

/// Stroke and fill of a shape.
#[derive(Clone, Copy)]
pub struct Style<'a> {
    pub stroke: &'a str,
    pub stroke_width: f64,
    pub fill: &'a str,
    pub opacity: f64,
    pub dash: Option<&'a str>,
}

impl<'a> Style<'a> {
    pub const fn stroke(color: &'a str, width: f64) -> Self {
        Self { stroke: color, stroke_width: width, fill: "none", opacity: 1.0, dash: None }
    }
    pub const fn fill(color: &'a str) -> Self {
        Self { stroke: "none", stroke_width: 0.0, fill: color, opacity: 1.0, dash: None }
    }
    pub const fn with_fill(mut self, fill: &'a str) -> Self {
        self.fill = fill;
        self
    }
    pub const fn opacity(mut self, o: f64) -> Self {
        self.opacity = o;
        self
    }
    pub const fn dashed(mut self, d: &'a str) -> Self {
        self.dash = Some(d);
        self
    }

    fn attrs(&self) -> String {
        let mut s = format!(
            r#"stroke="{}" stroke-width="{:.2}" fill="{}" opacity="{:.2}" stroke-linejoin="round""#,
            self.stroke, self.stroke_width, self.fill, self.opacity
        );
        if let Some(d) = self.dash {
            let _ = write!(s, r#" stroke-dasharray="{d}""#);
        }
        s
    }
}

fn esc(t: &str) -> String {
    t.replace('&', "&amp;").replace('<', "&lt;").replace('>', "&gt;")
}

impl Svg {
    pub fn new(width: f64, height: f64) -> Self {
        Self { width, height, body: String::new() }
    }

    /// Makes the picture at least `bottom` tall (a legend that needed more rows than planned).
    pub fn fit_height(&mut self, bottom: f64) {
        self.height = self.height.max(bottom);
    }

    pub fn polyline(&mut self, pts: &[(f64, f64)], style: Style) {
        if pts.len() < 2 {
            return;
        }
        let p: Vec<String> = pts.iter().map(|(x, y)| format!("{x:.2},{y:.2}")).collect();
        let _ = writeln!(self.body, r#"<polyline points="{}" {}/>"#, p.join(" "), style.attrs());
    }

    pub fn polygon(&mut self, pts: &[(f64, f64)], style: Style) {
        let p: Vec<String> = pts.iter().map(|(x, y)| format!("{x:.2},{y:.2}")).collect();
        let _ = writeln!(self.body, r#"<polygon points="{}" {}/>"#, p.join(" "), style.attrs());
    }

    pub fn circle(&mut self, c: (f64, f64), r: f64, style: Style) {
        let _ = writeln!(self.body, r#"<circle cx="{:.2}" cy="{:.2}" r="{r:.2}" {}/>"#, c.0, c.1, style.attrs());
    }

    pub fn line(&mut self, a: (f64, f64), b: (f64, f64), style: Style) {
        let _ = writeln!(
            self.body,
            r#"<line x1="{:.2}" y1="{:.2}" x2="{:.2}" y2="{:.2}" {}/>"#,
            a.0,
            a.1,
            b.0,
            b.1,
            style.attrs()
        );
    }

    pub fn rect(&mut self, x: f64, y: f64, w: f64, h: f64, style: Style) {
        let _ =
            writeln!(self.body, r#"<rect x="{x:.2}" y="{y:.2}" width="{w:.2}" height="{h:.2}" {}/>"#, style.attrs());
    }

    /// Text at `at`; `anchor` is `start`, `middle` or `end`.
    pub fn text(&mut self, at: (f64, f64), size: f64, anchor: &str, color: &str, text: &str) {
        let _ = writeln!(
            self.body,
            r#"<text x="{:.2}" y="{:.2}" font-family="sans-serif" font-size="{size:.1}" text-anchor="{anchor}" fill="{color}">{}</text>"#,
            at.0,
            at.1,
            esc(text)
        );
    }

    /// Rotated text (e.g. a y-axis label), rotated by `deg` about `at`.
    pub fn text_rotated(&mut self, at: (f64, f64), size: f64, deg: f64, text: &str) {
        let _ = writeln!(
            self.body,
            r#"<text x="{0:.2}" y="{1:.2}" font-family="sans-serif" font-size="{size:.1}" text-anchor="middle" transform="rotate({deg:.1} {0:.2} {1:.2})">{2}</text>"#,
            at.0,
            at.1,
            esc(text)
        );
    }

    /// Rotated text anchored at `anchor` ("start", "middle", "end"), rotated by `deg` about `at`.
    pub fn text_rotated_at(&mut self, at: (f64, f64), size: f64, deg: f64, anchor: &str, text: &str) {
        let _ = writeln!(
            self.body,
            r#"<text x="{0:.2}" y="{1:.2}" font-family="sans-serif" font-size="{size:.1}" text-anchor="{anchor}" transform="rotate({deg:.1} {0:.2} {1:.2})">{2}</text>"#,
            at.0,
            at.1,
            esc(text)
        );
    }

    /// Starts a group clipped to a rectangle; close it with [`Svg::end_group`].
    pub fn begin_clip(&mut self, id: &str, x: f64, y: f64, w: f64, h: f64) {
        let _ = writeln!(
            self.body,
            r#"<clipPath id="{id}"><rect x="{x:.2}" y="{y:.2}" width="{w:.2}" height="{h:.2}"/></clipPath><g clip-path="url(#{id})">"#
        );
    }

    /// Starts a group named for what it draws (`class`, escaped); close it with
    /// [`Svg::end_group`].
    pub fn begin_group(&mut self, class: &str) {
        let _ = writeln!(self.body, r#"<g class="{}">"#, esc(class));
    }

    pub fn end_group(&mut self) {
        self.body.push_str("</g>\n");
    }

    /// The document, on a white background of the final size.
    pub fn finish(self) -> String {
        format!(
            "<svg xmlns=\"http://www.w3.org/2000/svg\" width=\"{w:.0}\" height=\"{h:.0}\" viewBox=\"0 0 {w:.0} {h:.0}\">\n<rect x=\"0\" y=\"0\" width=\"{w:.0}\" height=\"{h:.0}\" fill=\"white\"/>\n{}</svg>\n",
            self.body,
            w = self.width,
            h = self.height
        )
    }
}
