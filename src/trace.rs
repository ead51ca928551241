//! `vislab trace`: replays a small command script on the simulated device for one frame
//! and writes its timeline, so the cost model can be explored by hand.
//!
//! # Script format
//!
//! One command per line, `#` starts a comment:
//!
//! ```text
//! draw 12          # draw object 12 (switches to its material's state when needed)
//! draw all         # draw every object
//! query q1 12 13   # query named q1 over the boxes of objects 12 and 13 (a multi-query)
//! poll q1          # non-blocking poll
//! wait q1          # blocking wait (the CPU stalls until the result arrives)
//! state query      # explicit state change; also: state material 2
//! nodes 100        # CPU work: visit 100 hierarchy nodes
//! sort 50          # CPU work: sort 50 render-queue items
//! ```

use crate::error::{Error, Result};
use std::collections::HashMap;
use vislab_raster::device::{CpuWork, Device, QueryHandle, RenderState};
use vislab_raster::Scene;

/// One script command.
#[derive(Clone, Debug, PartialEq)]
pub enum Step {
    Draw(u32),
    DrawAll,
    Query(String, Vec<u32>),
    Poll(String),
    Wait(String),
    State(RenderState),
    Work(CpuWork, u64),
}

/// Parses a script for `scene`; `source` names it in errors.
pub fn parse(text: &str, source: &str, scene: &Scene) -> Result<Vec<Step>> {
    let n = scene.objects.len();
    let mut steps = vec![];
    let mut names = vec![];
    for (i, raw) in text.lines().enumerate() {
        let err = |m: String| Error::at_line(source, i + 1, m);
        let words: Vec<&str> = raw.split('#').next().unwrap_or("").split_whitespace().collect();
        let Some(&cmd) = words.first() else { continue };
        let object = |w: &str| -> Result<u32> {
            w.parse::<u32>()
                .ok()
                .filter(|&o| (o as usize) < n)
                .ok_or_else(|| err(format!("'{w}' is not an object id of this scene (0..{n})")))
        };
        let count = |w: Option<&&str>| -> Result<u64> {
            w.and_then(|w| w.parse().ok()).ok_or_else(|| err(format!("'{cmd}' takes a count")))
        };
        let known = |w: Option<&&str>| -> Result<String> {
            let w = w.ok_or_else(|| err(format!("'{cmd}' takes a query name")))?;
            if names.iter().any(|n: &String| n == w) {
                Ok(w.to_string())
            } else {
                Err(err(format!("query '{w}' was not issued before")))
            }
        };
        let step = match (cmd, words.len()) {
            ("draw", 2) if words[1] == "all" => Step::DrawAll,
            ("draw", 2) => Step::Draw(object(words[1])?),
            ("query", k) if k >= 3 => {
                let objects = words[2..].iter().map(|w| object(w)).collect::<Result<Vec<_>>>()?;
                names.push(words[1].to_string());
                Step::Query(words[1].to_string(), objects)
            }
            ("poll", 2) => Step::Poll(known(words.get(1))?),
            ("wait", 2) => Step::Wait(known(words.get(1))?),
            ("state", 2) if words[1] == "query" => Step::State(RenderState::Query),
            ("state", 3) if words[1] == "material" => Step::State(RenderState::Shade(
                words[2]
                    .parse()
                    .ok()
                    .filter(|&m| (m as usize) < scene.materials.len())
                    .ok_or_else(|| err(format!("'{}' is not a material of this scene", words[2])))?,
            )),
            ("nodes", 2) => Step::Work(CpuWork::Nodes, count(words.get(1))?),
            ("sort", 2) => Step::Work(CpuWork::SortItems, count(words.get(1))?),
            _ => {
                return Err(err(format!(
                    "cannot read '{}' (see the script format in vislab trace --help)",
                    words.join(" ")
                )))
            }
        };
        steps.push(step);
    }
    if steps.is_empty() {
        return Err(Error::new(source, "the script has no commands"));
    }
    Ok(steps)
}

/// Runs the steps on `device` (inside a frame the caller began) and returns the query
/// results in order of their polls and waits: `(name, Some(count))` or `(name, None)`
/// for a poll that found nothing yet.
pub fn run(steps: &[Step], device: &mut dyn Device, scene: &Scene, frame: u32) -> Vec<(String, Option<u64>)> {
    let mut queries: HashMap<String, QueryHandle> = HashMap::new();
    let mut results = vec![];
    for step in steps {
        match step {
            Step::Draw(o) => device.draw(*o),
            Step::DrawAll => (0..scene.objects.len() as u32).for_each(|o| device.draw(o)),
            Step::Query(name, objects) => {
                let boxes: Vec<_> = objects.iter().map(|&o| scene.objects[o as usize].bounds(frame)).collect();
                queries.insert(name.clone(), device.issue_query(&boxes));
            }
            Step::Poll(name) => results.push((name.clone(), device.poll(queries[name]))),
            Step::Wait(name) => results.push((name.clone(), Some(device.wait(queries[name])))),
            Step::State(s) => device.set_state(*s),
            Step::Work(w, n) => device.cpu_work(*w, *n),
        }
    }
    results
}
