//! The report's table of contents: an id for every section heading and a list of links,
//! each top-level section with how many of its claims the tables mark reproduced (rows
//! of class `claim yes` / `claim no`) and how many targets met (`target met` / `target
//! missed`), so that a reader sees at the top where the reproduction holds.

/// What a section's tables mark: reproduced and not, met and missed.
#[derive(Default)]
struct Marks {
    yes: usize,
    no: usize,
    met: usize,
    missed: usize,
}

impl Marks {
    fn of(section: &str) -> Marks {
        let n = |class: &str| section.matches(&format!("class=\"{class}\"")).count();
        Marks { yes: n("claim yes"), no: n("claim no"), met: n("target met"), missed: n("target missed") }
    }

    fn add(&mut self, o: &Marks) {
        self.yes += o.yes;
        self.no += o.no;
        self.met += o.met;
        self.missed += o.missed;
    }

    fn summary(&self) -> String {
        let mut parts = vec![];
        if self.yes + self.no > 0 {
            parts.push(format!("{} of {} claims reproduced", self.yes, self.yes + self.no));
        }
        if self.met + self.missed > 0 {
            parts.push(format!("{} of {} targets met", self.met, self.met + self.missed));
        }
        if parts.is_empty() {
            String::new()
        } else {
            format!(" — {}", parts.join(", "))
        }
    }
}

/// A top-level section: its id, title, subsections (id, title) and marks.
struct Section {
    id: String,
    title: String,
    subs: Vec<(String, String)>,
    marks: Marks,
}

/// `html` with an id on each `<h2>` and `<h3>` (`s1`, `s1.2`, …), after the table of
/// contents that links to them.
pub fn with_contents(html: &str) -> String {
    let mut body = String::new();
    let mut sections: Vec<Section> = vec![];
    let mut rest = html;
    while let Some((at, level)) = ["2", "3"].iter().filter_map(|l| rest.find(&format!("<h{l}>")).map(|i| (i, *l))).min()
    {
        let close = format!("</h{level}>");
        let start = at + 4;
        let Some(len) = rest[start..].find(&close) else { break };
        let title = rest[start..start + len].to_string();
        append(&rest[..at], &mut sections, &mut body);
        let id = match (level, sections.last_mut()) {
            ("3", Some(parent)) => {
                let id = format!("{}.{}", parent.id, parent.subs.len() + 1);
                parent.subs.push((id.clone(), title.clone()));
                id
            }
            _ => {
                let id = format!("s{}", sections.len() + 1);
                sections.push(Section { id: id.clone(), title: title.clone(), subs: vec![], marks: Marks::default() });
                id
            }
        };
        body += &format!("<h{level} id=\"{id}\">{title}{close}");
        rest = &rest[start + len + close.len()..];
    }
    append(rest, &mut sections, &mut body);
    let mut nav = String::from("<nav><b>Contents</b><ul>\n");
    for s in &sections {
        let links: Vec<String> = s.subs.iter().map(|(id, t)| format!("<a href=\"#{id}\">{t}</a>")).collect();
        let subs = if links.is_empty() { String::new() } else { format!(": {}", links.join(", ")) };
        nav += &format!("<li><a href=\"#{}\">{}</a>{}{subs}</li>\n", s.id, s.title, s.marks.summary());
    }
    nav + "</ul></nav>\n" + &body
}

/// Text between headings: into the body, its marks to the current section.
fn append(text: &str, sections: &mut [Section], body: &mut String) {
    if let Some(s) = sections.last_mut() {
        s.marks.add(&Marks::of(text));
    }
    *body += text;
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn headings_get_ids_and_sections_count_their_marks() {
        let html = "<h2>Culling</h2>\n<h3>city</h3><table><tr class=\"claim yes\"></tr><tr class=\"claim no\"></tr>\
<tr class=\"claim yes\"></tr></table><h3>office</h3>\n<h2>Speed</h2><tr class=\"target missed\"></tr><h2>Scenes</h2><p>x</p>";
        let page = with_contents(html);
        assert!(page.contains("<h2 id=\"s1\">Culling</h2>"), "{page}");
        assert!(page.contains("<h3 id=\"s1.2\">office</h3>"), "{page}");
        assert!(page.contains("<h2 id=\"s3\">Scenes</h2><p>x</p>"), "{page}");
        assert!(page.contains(
            "<li><a href=\"#s1\">Culling</a> — 2 of 3 claims reproduced: <a href=\"#s1.1\">city</a>, <a href=\"#s1.2\">office</a></li>"
        ));
        assert!(page.contains("<li><a href=\"#s2\">Speed</a> — 0 of 1 targets met</li>"));
        assert!(page.contains("<li><a href=\"#s3\">Scenes</a></li>"));
        assert_eq!(page.matches("class=\"claim").count(), 3, "the body is kept whole");
    }
}
