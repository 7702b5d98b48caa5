//! The S-expression reader: parentheses, atoms and `;` comments, with a byte span on every
//! node. Everything PDDL-specific happens later, in `parse`.

use crate::diagnostic::{Diagnostic, Diagnostics};
use crate::source::{SourceFile, Span};
use std::sync::Arc;

/// Deeper nesting than this is refused: no real domain comes close, and it keeps the
/// recursive parser (and dropping the tree) far from the end of the stack on hostile input.
pub const MAX_DEPTH: usize = 200;

/// One node: an atom or a parenthesised list.
#[derive(Debug, Clone, PartialEq)]
pub struct SExpr {
    /// What the node is.
    pub kind: SExprKind,
    /// From the first character of the atom (or the `(`) to the last (or the `)`).
    pub span: Span,
}

/// Atom or list.
#[derive(Debug, Clone, PartialEq)]
pub enum SExprKind {
    /// A run of characters other than whitespace, parentheses and `;`, as written.
    Atom(String),
    /// `( ... )`.
    List(Vec<SExpr>),
}

impl SExpr {
    /// The atom's text as written, if this is an atom.
    pub fn atom(&self) -> Option<&str> {
        match &self.kind {
            SExprKind::Atom(text) => Some(text),
            SExprKind::List(_) => None,
        }
    }

    /// The elements, if this is a list.
    pub fn list(&self) -> Option<&[SExpr]> {
        match &self.kind {
            SExprKind::List(items) => Some(items),
            SExprKind::Atom(_) => None,
        }
    }

    /// True for an atom equal to `word`, ignoring case.
    pub fn is_word(&self, word: &str) -> bool {
        self.atom().is_some_and(|a| a.eq_ignore_ascii_case(word))
    }

    /// The lower-cased head atom of a list (`and` for `(and ...)`).
    pub fn head(&self) -> Option<String> {
        self.list()?.first()?.atom().map(str::to_lowercase)
    }
}

struct Open {
    start: usize,
    items: Vec<SExpr>,
}

/// Read every top-level S-expression of `file`.
///
/// Errors: a `)` that closes nothing, a `(` that is never closed (the diagnostic points at
/// that `(`, choosing the one that most probably lacks its `)`), nesting beyond
/// [`MAX_DEPTH`].
pub fn read(file: &Arc<SourceFile>) -> Result<Vec<SExpr>, Diagnostics> {
    let text = file.text();
    let bytes = text.as_bytes();
    let mut stack: Vec<Open> = Vec::new();
    let mut top: Vec<SExpr> = Vec::new();
    // A UTF-8 byte-order mark (Windows editors write one) is not part of the text.
    let mut i = if text.starts_with('\u{feff}') { 3 } else { 0 };
    while i < bytes.len() {
        let b = bytes[i];
        match b {
            b'(' => {
                if stack.len() >= MAX_DEPTH {
                    return Err(Diagnostic::error(
                        file,
                        Span::new(i, i + 1),
                        format!("parentheses are nested more than {MAX_DEPTH} deep"),
                    )
                    .into());
                }
                stack.push(Open {
                    start: i,
                    items: Vec::new(),
                });
                i += 1;
            }
            b')' => {
                let Some(open) = stack.pop() else {
                    return Err(Diagnostic::error(
                        file,
                        Span::new(i, i + 1),
                        "unexpected `)`: there is no open `(` for it to close",
                    )
                    .with_primary_label("closes nothing")
                    .into());
                };
                let node = SExpr {
                    kind: SExprKind::List(open.items),
                    span: Span::new(open.start, i + 1),
                };
                match stack.last_mut() {
                    Some(parent) => parent.items.push(node),
                    None => top.push(node),
                }
                i += 1;
            }
            b';' => {
                while i < bytes.len() && bytes[i] != b'\n' {
                    i += 1;
                }
            }
            _ if b.is_ascii_whitespace() => i += 1,
            _ => {
                let start = i;
                while i < bytes.len() {
                    let c = bytes[i];
                    if c == b'(' || c == b')' || c == b';' || c.is_ascii_whitespace() {
                        break;
                    }
                    i += 1;
                }
                // Only ASCII bytes end an atom, so `start..i` is on character boundaries.
                let node = SExpr {
                    kind: SExprKind::Atom(text[start..i].to_owned()),
                    span: Span::new(start, i),
                };
                match stack.last_mut() {
                    Some(parent) => parent.items.push(node),
                    None => top.push(node),
                }
            }
        }
    }
    if stack.is_empty() {
        return Ok(top);
    }
    Err(unclosed(file, &stack).into())
}

/// Sections that only ever appear directly inside `(define ...)`. When one of them turns
/// up inside another unclosed list, that list is almost surely the one missing its `)`.
const SECTION_KEYWORDS: &[&str] = &[
    ":action",
    ":durative-action",
    ":derived",
    ":predicates",
    ":functions",
    ":types",
    ":constants",
    ":requirements",
    ":objects",
    ":init",
    ":goal",
    ":metric",
];

fn is_section(items: &[SExpr]) -> bool {
    items
        .first()
        .and_then(SExpr::atom)
        .is_some_and(|a| SECTION_KEYWORDS.iter().any(|k| a.eq_ignore_ascii_case(k)))
}

/// A closed list that holds a section among its children (it took the `)` meant for its
/// parent), searched a few levels down.
fn closed_swallower(items: &[SExpr], depth: usize) -> Option<(Span, Span)> {
    if depth == 0 {
        return None;
    }
    for item in items {
        let Some(children) = item.list() else {
            continue;
        };
        if is_section(children)
            && let Some(inner) = children.iter().find(|c| c.list().is_some_and(is_section))
        {
            return Some((item.span, inner.span));
        }
        if let Some(found) = closed_swallower(children, depth - 1) {
            return Some(found);
        }
    }
    None
}

fn unclosed(file: &Arc<SourceFile>, stack: &[Open]) -> Diagnostic {
    // A section that swallowed the next section lacks its `)`; otherwise the outermost
    // unclosed `(` is the best guess (the `)` missing is the last one of the file).
    let open_swallower = stack.iter().enumerate().find_map(|(depth, open)| {
        if !is_section(&open.items) {
            return None;
        }
        let inner = open
            .items
            .iter()
            .find(|child| child.list().is_some_and(is_section))
            .map(|c| c.span)
            .or_else(|| {
                stack
                    .get(depth + 1)
                    .filter(|next| is_section(&next.items))
                    .map(|next| Span::new(next.start, next.start + 1))
            })?;
        Some((Span::new(open.start, open.start + 1), inner))
    });
    let swallower = open_swallower.or_else(|| {
        stack
            .iter()
            .find_map(|open| closed_swallower(&open.items, 3))
            .map(|(outer, inner)| (Span::new(outer.start, outer.start + 1), inner))
    });
    let (paren, swallowed) = match swallower {
        Some((outer, inner)) => (outer, Some(inner)),
        None => (Span::new(stack[0].start, stack[0].start + 1), None),
    };
    // The head of the list, as written: `(:durative-action goto_region`.
    let mut words = file.text()[paren.start + 1..]
        .split(|c: char| c.is_whitespace() || c == '(' || c == ')' || c == ';')
        .filter(|w| !w.is_empty());
    let what = match (words.next(), words.next()) {
        (Some(head), Some(name))
            if [":action", ":durative-action", ":derived"]
                .iter()
                .any(|k| head.eq_ignore_ascii_case(k)) =>
        {
            format!("`({head} {name}`")
        }
        (Some(head), _) => format!("`({head}`"),
        _ => "`(`".to_owned(),
    };
    let mut d = Diagnostic::error(
        file,
        paren,
        format!("unclosed parenthesis: the `(` of {what} is never closed"),
    )
    .with_primary_label("this `(` has no matching `)`");
    if let Some(inner) = swallowed {
        let mut words = file.text()[inner.start + 1..]
            .split(|c: char| c.is_whitespace() || c == '(' || c == ')')
            .filter(|w| !w.is_empty());
        let inner_what = match (words.next(), words.next()) {
            (Some(head), Some(name)) => format!("({head} {name}"),
            (Some(head), None) => format!("({head}"),
            _ => "(".to_owned(),
        };
        d = d
            .with_label(
                file,
                Span::new(inner.start, inner.start + 1),
                "so this section ends up inside it",
            )
            .with_note(format!("a `)` is probably missing before `{inner_what}`"));
    }
    d
}

#[cfg(test)]
mod tests {
    use super::*;

    fn read_str(text: &str) -> Result<Vec<SExpr>, Diagnostics> {
        read(&SourceFile::new("t.pddl", text))
    }

    #[test]
    fn spans_cover_atoms_and_lists() {
        let top = read_str("; c\n(a (bb c) ;x\n d)").unwrap();
        assert_eq!(top.len(), 1);
        assert_eq!(top[0].span, Span::new(4, 20));
        let items = top[0].list().unwrap();
        assert_eq!(items[0].atom(), Some("a"));
        assert_eq!(items[0].span, Span::new(5, 6));
        assert_eq!(items[1].span, Span::new(7, 13));
        assert_eq!(items[2].atom(), Some("d"));
    }

    #[test]
    fn byte_order_mark_is_skipped() {
        let top = read_str("\u{feff}(a)").unwrap();
        assert_eq!(top.len(), 1);
        assert_eq!(top[0].span, Span::new(3, 6));
    }

    #[test]
    fn stray_close_is_an_error_at_it() {
        let err = read_str("(a))").unwrap_err();
        let r = &err.records()[0];
        assert_eq!((r.line, r.column), (1, 4));
    }

    #[test]
    fn unclosed_points_at_outermost_when_nothing_swallowed() {
        let err = read_str("(a\n  (b c)\n  (d").unwrap_err();
        let r = &err.records()[0];
        assert_eq!((r.line, r.column), (1, 1));
    }

    #[test]
    fn unclosed_section_that_swallowed_the_next_is_blamed() {
        let text = "(define (domain d)\n (:action a :effect (p))\n (:action b :effect (and (q))\n (:action c :effect (r))";
        let err = read_str(text).unwrap_err();
        let r = &err.records()[0];
        assert_eq!((r.line, r.column), (3, 2), "{}", err.render());
    }
}
