//! No file of `crates/imucal/src` imports itself, directly or through other files (the rule of
//! ARCHITECTURE.md: imports point down).
//!
//! A hand-written scanner reads every `.rs` file, without comments, strings and `#[cfg(test)]`
//! items, and collects the files each one uses: `use` trees (grouped, renamed, `pub use`
//! re-exports), and paths in code that start at `crate`, `super`, `self`, a child module or a
//! name a `use` brought in. A path goes to the deepest file that exists (`a/b.rs`, `a/b/mod.rs`,
//! `a.rs`, `lib.rs`), so a child using what its parent re-exports uses the parent; `mod child;`
//! is a declaration, not a use. Files that reach each other are a strongly connected component;
//! every component of more than one file is a circle.

use std::collections::{BTreeMap, BTreeSet};
use std::path::Path;

/// Circles that run through rooms other developers are rebuilding; each is to be untied there,
/// and then removed from this list (a listed circle that no longer exists fails the test too, so
/// the list can only shrink).
const ALLOWED: &[(&[&str], &str)] = &[];

#[test]
fn no_file_of_the_library_imports_itself() {
    let src = Path::new(env!("CARGO_MANIFEST_DIR")).join("src");
    let files = read_sources(&src, &src);
    assert!(files.len() > 100, "read only {} files", files.len());
    let graph = Graph::new(&files);
    let circles = graph.circles();
    let allowed: BTreeSet<Vec<String>> = ALLOWED
        .iter()
        .map(|(files, _)| files.iter().map(|f| f.to_string()).collect())
        .collect();
    let found: BTreeSet<Vec<String>> = circles.iter().cloned().collect();
    let new: Vec<String> = circles
        .iter()
        .filter(|c| !allowed.contains(*c))
        .map(|c| graph.describe(c))
        .collect();
    assert!(
        new.is_empty(),
        "files that import themselves (move what both sides need one floor down):\n{}",
        new.join("\n")
    );
    let stale: Vec<&Vec<String>> = allowed.difference(&found).collect();
    assert!(
        stale.is_empty(),
        "these allowed circles are gone: remove them from ALLOWED: {stale:?}"
    );
}

/// The scanner itself: it must see each kind of use, and nothing else.
#[test]
fn the_scanner_sees_each_kind_of_use_and_no_other() {
    let files: BTreeMap<String, String> = [
        ("lib.rs", "pub mod a; pub mod b; pub mod c; pub mod d; pub use imucal_core as core;"),
        // a parent declaring its child, and a grouped use of a child
        ("a/mod.rs", "mod x; mod y; use self::{x::X, y};"),
        // a child using what its parent re-exports: a use of the parent
        ("a/x.rs", "use super::Y; pub struct X;"),
        ("a/y.rs", "pub struct Y;"),
        // a path in code through a renamed use
        ("b.rs", "use crate::c as see; fn f() { see::g(); }"),
        // a path in code from the root, behind a comment, a string and a test module
        (
            "c.rs",
            "// crate::d::h()\nfn g() { let _ = \"crate::d::h()\"; let _ = '\"'; crate::b::f(); }\n\
             #[cfg(test)] mod tests { use crate::d; }",
        ),
        // an external crate re-exported at the root is not a file; `pub(in crate::c)` is no use
        ("d.rs", "use crate::core::mat3; pub(in crate::c) fn h() {}"),
    ]
    .into_iter()
    .map(|(path, text)| (path.to_string(), text.to_string()))
    .collect();
    let graph = Graph::new(&files);
    let uses = |from: &str| -> Vec<&str> { graph.edges[from].keys().map(|s| s.as_str()).collect() };
    assert_eq!(uses("lib.rs"), Vec::<&str>::new());
    assert_eq!(uses("a/mod.rs"), ["a/x.rs", "a/y.rs"]);
    assert_eq!(uses("a/x.rs"), ["a/mod.rs"]);
    assert_eq!(uses("b.rs"), ["c.rs"]);
    assert_eq!(uses("c.rs"), ["b.rs"]);
    assert_eq!(uses("d.rs"), Vec::<&str>::new());
    assert_eq!(
        graph.circles(),
        [
            vec!["a/mod.rs".to_string(), "a/x.rs".to_string()],
            vec!["b.rs".to_string(), "c.rs".to_string()],
        ]
    );
}

/// Every `.rs` file under `dir`, keyed by its path from `root` with `/` separators.
fn read_sources(root: &Path, dir: &Path) -> BTreeMap<String, String> {
    let mut files = BTreeMap::new();
    for entry in std::fs::read_dir(dir).unwrap() {
        let path = entry.unwrap().path();
        if path.is_dir() {
            files.extend(read_sources(root, &path));
        } else if path.extension().is_some_and(|e| e == "rs") {
            let name = path.strip_prefix(root).unwrap().components();
            let name: Vec<String> = name
                .map(|c| c.as_os_str().to_string_lossy().into_owned())
                .collect();
            files.insert(name.join("/"), std::fs::read_to_string(&path).unwrap());
        }
    }
    files
}

#[derive(Clone, Debug, PartialEq)]
enum Token {
    Ident(String),
    /// `::`
    Path,
    Punct(char),
}

/// The tokens of a file that can make a path: identifiers, `::` and punctuation, without
/// comments, string, character and number literals.
fn tokens(text: &str) -> Vec<Token> {
    let c: Vec<char> = text.chars().collect();
    let mut out = Vec::new();
    let mut i = 0;
    while i < c.len() {
        let ch = c[i];
        if ch.is_whitespace() {
            i += 1;
        } else if c[i..].starts_with(&['/', '/']) {
            while i < c.len() && c[i] != '\n' {
                i += 1;
            }
        } else if c[i..].starts_with(&['/', '*']) {
            let mut depth = 0;
            while i < c.len() {
                if c[i..].starts_with(&['/', '*']) {
                    depth += 1;
                    i += 2;
                } else if c[i..].starts_with(&['*', '/']) {
                    depth -= 1;
                    i += 2;
                    if depth == 0 {
                        break;
                    }
                } else {
                    i += 1;
                }
            }
        } else if ch == '"' {
            i = skip_string(&c, i);
        } else if ch == '\'' {
            // a character literal, or the quote of a lifetime or label (then skipped alone)
            if c.get(i + 1) == Some(&'\\') {
                i += 3;
                while i < c.len() && c[i] != '\'' {
                    i += 1;
                }
                i += 1;
            } else if c.get(i + 2) == Some(&'\'') {
                i += 3;
            } else {
                i += 1;
            }
        } else if ch.is_ascii_digit() {
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
        } else if ch.is_alphabetic() || ch == '_' {
            let start = i;
            while i < c.len() && (c[i].is_alphanumeric() || c[i] == '_') {
                i += 1;
            }
            let word: String = c[start..i].iter().collect();
            let next = c.get(i).copied();
            if matches!(word.as_str(), "r" | "br" | "cr") && matches!(next, Some('"' | '#')) {
                let hashes = c[i..].iter().take_while(|&&h| h == '#').count();
                if c.get(i + hashes) == Some(&'"') {
                    i = skip_raw_string(&c, i + hashes + 1, hashes);
                    continue;
                }
                i += hashes; // a raw identifier `r#name`: the name follows
                continue;
            }
            if matches!(word.as_str(), "b" | "c") && next == Some('"') {
                i = skip_string(&c, i);
                continue;
            }
            if word == "b" && next == Some('\'') {
                continue; // a byte literal: the quote starts it
            }
            out.push(Token::Ident(word));
        } else if c[i..].starts_with(&[':', ':']) {
            out.push(Token::Path);
            i += 2;
        } else {
            out.push(Token::Punct(ch));
            i += 1;
        }
    }
    out
}

/// The index after the string literal whose opening quote is at `i`.
fn skip_string(c: &[char], mut i: usize) -> usize {
    i += 1;
    while i < c.len() && c[i] != '"' {
        i += if c[i] == '\\' { 2 } else { 1 };
    }
    i + 1
}

/// The index after the raw string whose text starts at `i`, closed by `"` and `hashes` `#`.
fn skip_raw_string(c: &[char], mut i: usize, hashes: usize) -> usize {
    while i < c.len() {
        if c[i] == '"'
            && c[i + 1..]
                .iter()
                .take(hashes)
                .filter(|&&h| h == '#')
                .count()
                == hashes
        {
            return i + 1 + hashes;
        }
        i += 1;
    }
    i
}

/// `tokens` without the items marked `#[cfg(test)]` (test modules, test-only uses and files).
fn without_tests(tokens: Vec<Token>) -> Vec<Token> {
    let ident = |t: &Token, s: &str| matches!(t, Token::Ident(w) if w == s);
    let mut out = Vec::new();
    let mut i = 0;
    while i < tokens.len() {
        let cfg_test = tokens.len() > i + 6
            && tokens[i] == Token::Punct('#')
            && tokens[i + 1] == Token::Punct('[')
            && ident(&tokens[i + 2], "cfg")
            && tokens[i + 3] == Token::Punct('(')
            && ident(&tokens[i + 4], "test")
            && tokens[i + 5] == Token::Punct(')')
            && tokens[i + 6] == Token::Punct(']');
        if !cfg_test {
            out.push(tokens[i].clone());
            i += 1;
            continue;
        }
        i += 7;
        // the item ends at its first `;` outside brackets, or at the end of its first `{}`
        // block (a `use` ends at its `;` whatever braces it groups)
        let is_use = tokens[i..]
            .iter()
            .find(|t| !matches!(t, Token::Ident(w) if w == "pub"))
            .is_some_and(|t| ident(t, "use"));
        let mut depth = 0usize;
        while i < tokens.len() {
            let t = &tokens[i];
            i += 1;
            match t {
                Token::Punct('(' | '[') => depth += 1,
                Token::Punct(')' | ']') => depth = depth.saturating_sub(1),
                Token::Punct('{') if !is_use => {
                    let mut braces = 1;
                    while i < tokens.len() && braces > 0 {
                        match tokens[i] {
                            Token::Punct('{') => braces += 1,
                            Token::Punct('}') => braces -= 1,
                            _ => {}
                        }
                        i += 1;
                    }
                    break;
                }
                Token::Punct(';') if depth == 0 => break,
                _ => {}
            }
        }
    }
    out
}

/// The files of the crate and the files each one uses.
struct Graph {
    /// file -> used file -> the first path that uses it
    edges: BTreeMap<String, BTreeMap<String, String>>,
}

/// What a name brought in by a `use` stands for.
#[derive(Clone)]
enum Name {
    /// A path in this crate, from its root.
    Crate(Vec<String>),
    /// Something outside the crate (`std`, another crate).
    Outside,
}

impl Graph {
    fn new(files: &BTreeMap<String, String>) -> Graph {
        // module path (from the root) -> file
        let modules: BTreeMap<Vec<String>, String> =
            files.keys().map(|f| (module_of(f), f.clone())).collect();
        let tokens: BTreeMap<&String, Vec<Token>> = files
            .iter()
            .map(|(f, text)| (f, without_tests(tokens(text))))
            .collect();
        // names each file's `use`s bring in that stand for things outside the crate
        let outside: BTreeMap<&String, BTreeSet<String>> = tokens
            .iter()
            .map(|(f, t)| {
                let names = Scan::new(&modules, module_of(f))
                    .uses(t)
                    .into_iter()
                    .filter(|(_, name)| matches!(name, Name::Outside))
                    .map(|(alias, _)| alias)
                    .collect();
                (*f, names)
            })
            .collect();
        let mut edges = BTreeMap::new();
        for (file, tokens) in &tokens {
            let scan = Scan::new(&modules, module_of(file));
            let mut used = BTreeMap::new();
            for path in scan.paths(tokens) {
                let Some((depth, target)) = (0..=path.len())
                    .rev()
                    .find_map(|n| modules.get(&path[..n]).map(|f| (n, f)))
                else {
                    continue;
                };
                let through_outside = path
                    .get(depth)
                    .is_some_and(|next| outside[target].contains(next));
                if target != *file && !through_outside {
                    used.entry(target.clone())
                        .or_insert_with(|| format!("crate::{}", path.join("::")));
                }
            }
            edges.insert((*file).clone(), used);
        }
        Graph { edges }
    }

    /// The strongly connected components of more than one file, each sorted, in order.
    fn circles(&self) -> Vec<Vec<String>> {
        let names: Vec<&String> = self.edges.keys().collect();
        let index: BTreeMap<&String, usize> =
            names.iter().enumerate().map(|(i, n)| (*n, i)).collect();
        let next: Vec<Vec<usize>> = names
            .iter()
            .map(|n| {
                self.edges[*n]
                    .keys()
                    .filter_map(|m| index.get(m).copied())
                    .collect()
            })
            .collect();
        // Tarjan's algorithm, iterative
        let n = names.len();
        let (mut order, mut low, mut on_stack) = (vec![usize::MAX; n], vec![0; n], vec![false; n]);
        let (mut stack, mut count, mut components) = (Vec::new(), 0, Vec::new());
        for root in 0..n {
            if order[root] != usize::MAX {
                continue;
            }
            let mut call: Vec<(usize, usize)> = vec![(root, 0)];
            order[root] = count;
            low[root] = count;
            count += 1;
            stack.push(root);
            on_stack[root] = true;
            while let Some(&(v, k)) = call.last() {
                if let Some(&w) = next[v].get(k) {
                    call.last_mut().unwrap().1 += 1;
                    if order[w] == usize::MAX {
                        order[w] = count;
                        low[w] = count;
                        count += 1;
                        stack.push(w);
                        on_stack[w] = true;
                        call.push((w, 0));
                    } else if on_stack[w] {
                        low[v] = low[v].min(order[w]);
                    }
                    continue;
                }
                call.pop();
                if let Some(&(parent, _)) = call.last() {
                    low[parent] = low[parent].min(low[v]);
                }
                if low[v] == order[v] {
                    let mut component = Vec::new();
                    while let Some(w) = stack.pop() {
                        on_stack[w] = false;
                        component.push(names[w].clone());
                        if w == v {
                            break;
                        }
                    }
                    if component.len() > 1 {
                        component.sort();
                        components.push(component);
                    }
                }
            }
        }
        components.sort();
        components
    }

    /// A circle's files and, for each use between them, the path that makes it.
    fn describe(&self, circle: &[String]) -> String {
        let mut lines = vec![format!("circle {circle:?}:")];
        for from in circle {
            for (to, path) in &self.edges[from] {
                if circle.contains(to) {
                    lines.push(format!("  {from} -> {to} (`{path}`)"));
                }
            }
        }
        lines.join("\n")
    }
}

/// The module path of a file: `a/b.rs` and `a/b/mod.rs` are `a::b`, `lib.rs` the root.
fn module_of(file: &str) -> Vec<String> {
    let mut parts: Vec<String> = file.split('/').map(str::to_string).collect();
    let last = parts.pop().unwrap();
    let stem = last.trim_end_matches(".rs");
    if stem != "mod" && !(parts.is_empty() && stem == "lib") {
        parts.push(stem.to_string());
    }
    parts
}

/// The paths of one file, resolved from the crate's root.
struct Scan<'a> {
    modules: &'a BTreeMap<Vec<String>, String>,
    file_module: Vec<String>,
}

impl<'a> Scan<'a> {
    fn new(modules: &'a BTreeMap<Vec<String>, String>, file_module: Vec<String>) -> Self {
        Scan {
            modules,
            file_module,
        }
    }

    /// Each name the file's `use`s bring in, with what it stands for.
    fn uses(&self, tokens: &[Token]) -> Vec<(String, Name)> {
        let mut names = Vec::new();
        self.walk(tokens, &mut names, &mut Vec::new());
        names
    }

    /// Every path of the file that leads into the crate, from the root.
    fn paths(&self, tokens: &[Token]) -> Vec<Vec<String>> {
        let mut paths = Vec::new();
        self.walk(tokens, &mut Vec::new(), &mut paths);
        paths
    }

    fn walk(
        &self,
        tokens: &[Token],
        names: &mut Vec<(String, Name)>,
        paths: &mut Vec<Vec<String>>,
    ) {
        let mut scope: BTreeMap<String, Name> = BTreeMap::new();
        // inline modules (`mod name { .. }`) open at a brace depth
        let mut inline: Vec<(String, usize)> = Vec::new();
        let mut depth = 0usize;
        let mut i = 0;
        while i < tokens.len() {
            let module = || -> Vec<String> {
                let mut m = self.file_module.clone();
                m.extend(inline.iter().map(|(n, _)| n.clone()));
                m
            };
            match &tokens[i] {
                Token::Punct('{') => depth += 1,
                Token::Punct('}') => {
                    depth = depth.saturating_sub(1);
                    if inline.last().is_some_and(|(_, d)| *d == depth) {
                        inline.pop();
                    }
                }
                Token::Ident(w) if w == "mod" => {
                    if let (Some(Token::Ident(name)), Some(Token::Punct('{'))) =
                        (tokens.get(i + 1), tokens.get(i + 2))
                    {
                        inline.push((name.clone(), depth));
                    }
                }
                Token::Ident(w) if w == "use" => {
                    let end = tokens[i..]
                        .iter()
                        .position(|t| *t == Token::Punct(';'))
                        .map_or(tokens.len(), |p| i + p);
                    let mut leaves = Vec::new();
                    use_tree(&tokens[i + 1..end], &[], &mut leaves);
                    for (path, alias) in leaves {
                        let name = self.resolve(&module(), &path, &scope);
                        if let Name::Crate(p) = &name {
                            paths.push(p.clone());
                        }
                        if let Some(alias) = alias {
                            scope.insert(alias.clone(), name.clone());
                            names.push((alias, name));
                        }
                    }
                    i = end;
                }
                Token::Ident(first)
                    if tokens.get(i + 1) == Some(&Token::Path)
                        && (i == 0 || tokens[i - 1] != Token::Path)
                        && !(i > 0 && tokens[i - 1] == Token::Ident("in".into())) =>
                {
                    let mut path = vec![first.clone()];
                    let mut j = i + 1;
                    while tokens.get(j) == Some(&Token::Path) {
                        match tokens.get(j + 1) {
                            Some(Token::Ident(w)) => path.push(w.clone()),
                            _ => break,
                        }
                        j += 2;
                    }
                    if let Name::Crate(p) = self.resolve(&module(), &path, &scope) {
                        paths.push(p);
                    }
                    i = j;
                    continue;
                }
                _ => {}
            }
            i += 1;
        }
    }

    /// A path written in `module`, from the crate's root; `Outside` when it leaves the crate.
    fn resolve(&self, module: &[String], path: &[String], scope: &BTreeMap<String, Name>) -> Name {
        let mut at: Vec<String> = match path[0].as_str() {
            "crate" => Vec::new(),
            "self" | "super" => module.to_vec(),
            first => match scope.get(first) {
                Some(Name::Crate(p)) => p.clone(),
                Some(Name::Outside) => return Name::Outside,
                None => {
                    let mut child = module.to_vec();
                    child.push(first.to_string());
                    if !self.modules.contains_key(&child) {
                        return Name::Outside;
                    }
                    child
                }
            },
        };
        let mut rest = &path[1..];
        if path[0] == "super" {
            rest = path;
        }
        while let Some(s) = rest.first().filter(|s| *s == "super" || *s == "self") {
            if s == "super" {
                at.pop();
            }
            rest = &rest[1..];
        }
        at.extend(rest.iter().cloned());
        Name::Crate(at)
    }
}

/// The leaves of a `use` tree: each full path, and the name it brings in (none for `*`).
fn use_tree(tokens: &[Token], prefix: &[String], leaves: &mut Vec<(Vec<String>, Option<String>)>) {
    let mut i = 0;
    let mut path = prefix.to_vec();
    while i < tokens.len() {
        match &tokens[i] {
            Token::Ident(w) if w == "as" => {
                if let Some(Token::Ident(alias)) = tokens.get(i + 1) {
                    leaves.push((path.clone(), Some(alias.clone())));
                }
                path = prefix.to_vec();
                i += 2;
                continue;
            }
            Token::Ident(w) => path.push(w.clone()),
            Token::Path => {}
            Token::Punct('*') => {
                leaves.push((path.clone(), None));
                path = prefix.to_vec();
            }
            Token::Punct('{') => {
                let mut depth = 1;
                let start = i + 1;
                let mut j = start;
                let mut items = Vec::new();
                let mut item_start = start;
                while j < tokens.len() && depth > 0 {
                    match tokens[j] {
                        Token::Punct('{') => depth += 1,
                        Token::Punct('}') => depth -= 1,
                        Token::Punct(',') if depth == 1 => {
                            items.push(&tokens[item_start..j]);
                            item_start = j + 1;
                        }
                        _ => {}
                    }
                    j += 1;
                }
                items.push(&tokens[item_start..j.saturating_sub(1).max(item_start)]);
                for item in items.into_iter().filter(|item| !item.is_empty()) {
                    use_tree(item, &path, leaves);
                }
                path = prefix.to_vec();
                i = j;
                continue;
            }
            _ => {}
        }
        i += 1;
    }
    if path.len() > prefix.len() {
        let last = path.last().cloned().unwrap();
        let alias = if last == "self" {
            path.pop();
            path.last().cloned()
        } else {
            Some(last)
        };
        leaves.push((path, alias));
    }
}
