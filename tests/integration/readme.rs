//! The README as a front door: short, and every link in it and in the guide
//! (`library/guide/`) leads somewhere — to a file that exists and, for `#anchor`, to a heading
//! of that file (GitHub's anchor rules). Every guide file is linked from the README.

use std::collections::{BTreeSet, HashMap};
use std::path::{Component, Path, PathBuf};

/// The README's length at most.
const README_LINES: usize = 400;

fn root() -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR"))
}

/// The guide's files, sorted.
fn guide_files(root: &Path) -> Vec<PathBuf> {
    let mut files: Vec<PathBuf> = std::fs::read_dir(root.join("library/guide"))
        .expect("library/guide exists")
        .map(|entry| entry.unwrap().path())
        .filter(|path| path.extension().is_some_and(|ext| ext == "md"))
        .collect();
    files.sort();
    files
}

/// `text` with fenced code blocks blanked (their lines kept empty, so line numbers hold).
fn without_fences(text: &str) -> String {
    let mut out = String::with_capacity(text.len());
    let mut fence: Option<&str> = None;
    for line in text.lines() {
        let trimmed = line.trim_start();
        let marker = ["```", "~~~"].into_iter().find(|m| trimmed.starts_with(m));
        match (fence, marker) {
            (None, Some(m)) => fence = Some(m),
            (Some(open), Some(m)) if open == m => fence = None,
            (None, None) => out.push_str(line),
            _ => {}
        }
        out.push('\n');
    }
    out
}

/// `text` (fences already blanked) with inline code spans removed: a run of `n` backticks up
/// to the next run of exactly `n`, across lines. A run with no closing one is kept.
fn without_code_spans(text: &str) -> String {
    let chars: Vec<char> = text.chars().collect();
    let run_at = |i: usize| chars[i..].iter().take_while(|&&c| c == '`').count();
    let mut out = String::with_capacity(text.len());
    let mut i = 0;
    while i < chars.len() {
        if chars[i] != '`' {
            out.push(chars[i]);
            i += 1;
            continue;
        }
        let n = run_at(i);
        let mut j = i + n;
        let mut close = None;
        while j < chars.len() {
            if chars[j] == '`' {
                let m = run_at(j);
                if m == n {
                    close = Some(j + m);
                    break;
                }
                j += m;
            } else {
                j += 1;
            }
        }
        match close {
            Some(end) => {
                // Keep the newlines, so what follows stays on its line.
                out.extend(chars[i..end].iter().filter(|&&c| c == '\n'));
                i = end;
            }
            None => {
                out.extend(&chars[i..i + n]);
                i += n;
            }
        }
    }
    out
}

/// The targets of the inline links and images `[text](target)` / `![alt](target)` of a
/// markdown text, with their line numbers, outside code.
fn links(markdown: &str) -> Vec<(usize, String)> {
    let text = without_code_spans(&without_fences(markdown));
    let mut found = Vec::new();
    let mut line = 1;
    let mut rest = text.as_str();
    while let Some(at) = rest.find("](") {
        line += rest[..at].matches('\n').count();
        let after = &rest[at + 2..];
        let after = after.strip_prefix('<').unwrap_or(after);
        let end = after
            .find(|c: char| c == ')' || c == '>' || c.is_whitespace())
            .unwrap_or(after.len());
        found.push((line, after[..end].to_string()));
        rest = &rest[at + 2..];
    }
    found
}

/// The GitHub anchor of a heading's text: lower case, code marks and punctuation dropped,
/// spaces as `-`.
fn anchor(heading: &str) -> String {
    heading
        .trim()
        .to_lowercase()
        .chars()
        .filter_map(|c| match c {
            ' ' => Some('-'),
            c if c.is_alphanumeric() || c == '-' || c == '_' => Some(c),
            _ => None,
        })
        .collect()
}

/// The anchors of a markdown text's headings (outside code), a repeated one numbered `-1`,
/// `-2`, … as GitHub does.
fn anchors(markdown: &str) -> BTreeSet<String> {
    let mut seen: HashMap<String, usize> = HashMap::new();
    let mut out = BTreeSet::new();
    for line in without_fences(markdown).lines() {
        let hashes = line.chars().take_while(|&c| c == '#').count();
        if !(1..=6).contains(&hashes) || !line[hashes..].starts_with(' ') {
            continue;
        }
        let text = line[hashes..].trim().trim_end_matches('#');
        let base = anchor(text);
        let count = seen.entry(base.clone()).or_insert(0);
        out.insert(if *count == 0 {
            base.clone()
        } else {
            format!("{base}-{count}")
        });
        *count += 1;
    }
    out
}

/// `path` with `.` and `..` resolved lexically.
fn normalized(path: &Path) -> PathBuf {
    let mut out = PathBuf::new();
    for part in path.components() {
        match part {
            Component::CurDir => {}
            Component::ParentDir => {
                out.pop();
            }
            other => out.push(other),
        }
    }
    out
}

/// Checks every relative link and image of the markdown `file`: the file it names exists and
/// an `#anchor` into a markdown file is one of its headings. Returns the problems, and the
/// files linked.
fn check_links(file: &Path) -> (Vec<String>, BTreeSet<PathBuf>) {
    let text = std::fs::read_to_string(file).unwrap();
    let dir = file.parent().unwrap();
    let mut problems = Vec::new();
    let mut linked = BTreeSet::new();
    for (line, target) in links(&text) {
        let lower = target.to_lowercase();
        if lower.starts_with("http://")
            || lower.starts_with("https://")
            || lower.starts_with("mailto:")
        {
            continue;
        }
        let at = format!("{}:{line}: ({target})", file.display());
        let (path, fragment) = match target.split_once('#') {
            Some((path, fragment)) => (path, Some(fragment)),
            None => (target.as_str(), None),
        };
        let resolved = if path.is_empty() {
            file.to_path_buf()
        } else {
            normalized(&dir.join(path))
        };
        if target.is_empty() || !resolved.exists() {
            problems.push(format!("{at}: no such file {}", resolved.display()));
            continue;
        }
        if let Some(fragment) = fragment {
            if resolved.extension().is_some_and(|ext| ext == "md") {
                let headings = anchors(&std::fs::read_to_string(&resolved).unwrap());
                if !headings.contains(fragment) {
                    problems.push(format!(
                        "{at}: no heading #{fragment} in {} (it has {headings:?})",
                        resolved.display()
                    ));
                }
            }
        }
        linked.insert(resolved);
    }
    (problems, linked)
}

#[test]
fn the_readme_is_short() {
    let text = std::fs::read_to_string(root().join("README.md")).unwrap();
    let lines = text.lines().count();
    assert!(
        lines <= README_LINES,
        "README.md has {lines} lines, more than {README_LINES}: move reference text into library/guide/"
    );
}

#[test]
fn every_link_of_the_readme_and_the_guide_resolves() {
    let root = root();
    let guide = guide_files(&root);
    assert!(!guide.is_empty(), "library/guide/ holds no markdown files");
    let mut problems = Vec::new();
    for file in std::iter::once(root.join("README.md")).chain(guide) {
        problems.extend(check_links(&file).0);
    }
    assert!(
        problems.is_empty(),
        "broken links:\n{}",
        problems.join("\n")
    );
}

#[test]
fn every_guide_file_is_linked_from_the_readme() {
    let root = root();
    let (_, linked) = check_links(&root.join("README.md"));
    let missing: Vec<String> = guide_files(&root)
        .into_iter()
        .filter(|file| !linked.contains(&normalized(file)))
        .map(|file| file.display().to_string())
        .collect();
    assert!(
        missing.is_empty(),
        "guide files the README does not link: {missing:?}"
    );
}

/// The checks themselves find what they are for: a missing file, a missing anchor, and not
/// a link in code; anchors follow GitHub's rules.
#[test]
fn the_link_check_finds_broken_links_and_anchors() {
    assert_eq!(
        anchor("Motion queries (chapters 7, 8)"),
        "motion-queries-chapters-7-8"
    );
    assert_eq!(
        anchor("Python: `import kinatlas`"),
        "python-import-kinatlas"
    );
    assert_eq!(
        anchor("Where it lives, building and opening"),
        "where-it-lives-building-and-opening"
    );
    assert_eq!(
        anchors("# A\n## JSON\n```\n# not a heading\n```\n### JSON\n#no\n"),
        BTreeSet::from(["a", "json", "json-1"].map(String::from))
    );
    let dir = std::env::temp_dir().join(format!("kinatlas-readme-check-{}", std::process::id()));
    std::fs::create_dir_all(dir.join("guide")).unwrap();
    std::fs::write(dir.join("guide/topic.md"), "# Topic\n\n## JSON\n").unwrap();
    let doc = dir.join("doc.md");
    std::fs::write(
        &doc,
        "[ok](guide/topic.md#json) [ok](#here) [web](https://example.org/x) `[code](gone.md)`\n\
         ```\n[fenced](gone.md)\n```\n# Here\n[gone](guide/gone.md) and [no anchor](guide/topic.md#nope)\n\
         ![picture](guide/missing.png) [no here](#there)\n",
    )
    .unwrap();
    let (problems, linked) = check_links(&doc);
    std::fs::remove_dir_all(&dir).unwrap();
    assert_eq!(problems.len(), 4, "{problems:#?}");
    for (problem, what) in problems
        .iter()
        .zip(["guide/gone.md", "#nope", "missing.png", "#there"])
    {
        assert!(problem.contains(what), "{problem} should be about {what}");
    }
    assert!(problems[0].contains("doc.md:6:"), "{}", problems[0]);
    assert!(linked.contains(&dir.join("guide/topic.md")));
}
