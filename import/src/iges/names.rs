//! Names and groups: a 406 form 15 (name property) an entity points to after its own
//! parameters, or its directory-entry label and subscript; 402 groups (forms 1, 7, 14, 15)
//! of surfaces, which become the scene's parts.

use super::model::{Entry, Model};
use super::params::{Params, R};

/// How many parameters an entity's own definition has (after the type), where it is known:
/// the associativity and property pointers follow them.
fn own_len(p: &Params) -> R<Option<usize>> {
    Ok(Some(match p.etype {
        128 => {
            let (n1, n2) = (p.count(1, 1 << 20)? + 1, p.count(2, 1 << 20)? + 1);
            let (m1, m2) = (p.count(3, 30)?, p.count(4, 30)?);
            9 + (n1 + m1 + 1) + (n2 + m2 + 1) + 4 * n1 * n2 + 4
        }
        144 => 4 + p.count(3, 1 << 20)?,
        120 => 4,
        114 => {
            let (m, n) = (p.count(3, 1 << 16)?, p.count(4, 1 << 16)?);
            4 + (m + 1) + (n + 1) + 48 * (m + 1) * (n + 1)
        }
        402 => 1 + p.count(1, 1 << 24)?,
        _ => return Ok(None),
    }))
}

/// The first 406 form 15 (name) among the entity's property pointers.
fn name_property(model: &Model, p: &Params) -> Option<String> {
    let own = own_len(p).ok()??;
    if own + 1 >= p.len() {
        return None;
    }
    let na = p.count(own + 1, 1 << 20).ok()?;
    let np_at = own + 2 + na;
    let np = p.count(np_at, 1 << 20).ok()?;
    (0..np).find_map(|k| {
        let e = model.entry(p.int(np_at + 1 + k).ok()?, p.line(np_at + 1 + k)).ok()?;
        if e.etype != 406 || e.form != 15 {
            return None;
        }
        let q = model.params(e).ok()?;
        q.tokens.get(2).map(|t| t.text.trim().to_string()).filter(|s| !s.is_empty())
    })
}

/// The entity's name: its 406 name property, else its DE label, else empty.
pub fn entity_name(model: &Model, e: &Entry) -> String {
    if let Some(n) = model.params(e).ok().and_then(|p| name_property(model, &p)) {
        return n;
    }
    e.label.clone()
}

/// A 402 group: its name and member directory pointers.
#[derive(Clone, Debug)]
pub struct Group {
    pub name: String,
    pub members: Vec<usize>,
}

/// The file's 402 groups (forms 1, 7, 14, 15); members that are not entries are dropped.
pub fn groups(model: &Model) -> Vec<Group> {
    let mut out = Vec::new();
    for e in model.entries.iter().filter(|e| e.etype == 402 && matches!(e.form, 1 | 7 | 14 | 15)) {
        let Ok(p) = model.params(e) else { continue };
        let Ok(n) = p.count(1, 1 << 24) else { continue };
        let members = (0..n)
            .filter_map(|k| p.int(2 + k).ok())
            .filter_map(|ptr| model.entry(ptr, e.line).ok().map(|m| m.de))
            .collect();
        let name = name_property(model, &p)
            .unwrap_or_else(|| if e.label.is_empty() { format!("group D {}", e.de) } else { e.label.clone() });
        out.push(Group { name, members });
    }
    out
}
