//! A unified diff of two texts, line by line: what `porl fmt --check` shows
//! for a file that is not formatted.

/// Lines of context around each change.
const CONTEXT: usize = 3;

/// Above this many cells (lines of one middle times lines of the other), the
/// changed middle of the two texts is shown as removed and added whole
/// rather than matched line by line.
const MAX_CELLS: usize = 4_000_000;

/// One step from `old` to `new`.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
enum Op {
    /// Line `i` of `old` is line `j` of `new`.
    Same(usize, usize),
    /// Line `i` of `old` is removed.
    Del(usize),
    /// Line `j` of `new` is added.
    Add(usize),
}

/// The unified diff from `old` (named `old_name`) to `new` (`new_name`), with
/// three lines of context; empty when the texts are equal. A last line
/// without a newline is marked `\ No newline at end of file`.
pub fn unified_diff(old: &str, new: &str, old_name: &str, new_name: &str) -> String {
    if old == new {
        return String::new();
    }
    let a: Vec<&str> = old.split_inclusive('\n').collect();
    let b: Vec<&str> = new.split_inclusive('\n').collect();
    let ops = script(&a, &b);
    // The lines of each text before each step.
    let mut before = Vec::with_capacity(ops.len());
    let (mut i, mut j) = (0, 0);
    for op in &ops {
        before.push((i, j));
        match op {
            Op::Same(..) => (i, j) = (i + 1, j + 1),
            Op::Del(_) => i += 1,
            Op::Add(_) => j += 1,
        }
    }
    let mut out = format!("--- {old_name}\n+++ {new_name}\n");
    // The changes, as ranges of `ops`, grouped when their contexts touch.
    let changed: Vec<usize> = (0..ops.len())
        .filter(|&k| !matches!(ops[k], Op::Same(..)))
        .collect();
    let mut k = 0;
    while k < changed.len() {
        let mut last = k;
        while last + 1 < changed.len() && changed[last + 1] - changed[last] <= 2 * CONTEXT + 1 {
            last += 1;
        }
        let from = changed[k].saturating_sub(CONTEXT);
        let to = (changed[last] + CONTEXT + 1).min(ops.len());
        hunk(&mut out, &ops[from..to], before[from], &a, &b);
        k = last + 1;
    }
    out
}

/// One `@@ -l,s +l,s @@` hunk of `ops`, which starts after `before` lines
/// of each text.
fn hunk(out: &mut String, ops: &[Op], before: (usize, usize), a: &[&str], b: &[&str]) {
    let (mut old_n, mut new_n) = (0, 0);
    let mut body = String::new();
    for op in ops {
        let (mark, line) = match *op {
            Op::Same(i, _) => {
                old_n += 1;
                new_n += 1;
                (' ', a[i])
            }
            Op::Del(i) => {
                old_n += 1;
                ('-', a[i])
            }
            Op::Add(j) => {
                new_n += 1;
                ('+', b[j])
            }
        };
        body.push(mark);
        match line.strip_suffix('\n') {
            Some(l) => {
                body.push_str(l);
                body.push('\n');
            }
            None => {
                body.push_str(line);
                body.push_str("\n\\ No newline at end of file\n");
            }
        }
    }
    // A range that shows no line of its text starts at the line before.
    let start = |before: usize, n: usize| if n == 0 { before } else { before + 1 };
    out.push_str(&format!(
        "@@ -{},{old_n} +{},{new_n} @@\n",
        start(before.0, old_n),
        start(before.1, new_n)
    ));
    out.push_str(&body);
}

/// An edit script from `a` to `b`: the common prefix and suffix, and between
/// them a longest common subsequence (or, when the middle is too large, all
/// of it removed and added).
fn script(a: &[&str], b: &[&str]) -> Vec<Op> {
    let prefix = a.iter().zip(b).take_while(|(x, y)| x == y).count();
    let suffix = a[prefix..]
        .iter()
        .rev()
        .zip(b[prefix..].iter().rev())
        .take_while(|(x, y)| x == y)
        .count();
    let (ma, mb) = (&a[prefix..a.len() - suffix], &b[prefix..b.len() - suffix]);
    let mut ops: Vec<Op> = (0..prefix).map(|i| Op::Same(i, i)).collect();
    let (n, m) = (ma.len(), mb.len());
    if n.saturating_mul(m) <= MAX_CELLS {
        // lcs[i][j]: the longest common subsequence of ma[i..] and mb[j..].
        let w = m + 1;
        let mut lcs = vec![0u32; (n + 1) * w];
        for i in (0..n).rev() {
            for j in (0..m).rev() {
                lcs[i * w + j] = if ma[i] == mb[j] {
                    lcs[(i + 1) * w + j + 1] + 1
                } else {
                    lcs[(i + 1) * w + j].max(lcs[i * w + j + 1])
                };
            }
        }
        let (mut i, mut j) = (0, 0);
        while i < n || j < m {
            if i < n && j < m && ma[i] == mb[j] {
                ops.push(Op::Same(prefix + i, prefix + j));
                i += 1;
                j += 1;
            } else if j == m || (i < n && lcs[(i + 1) * w + j] >= lcs[i * w + j + 1]) {
                ops.push(Op::Del(prefix + i));
                i += 1;
            } else {
                ops.push(Op::Add(prefix + j));
                j += 1;
            }
        }
    } else {
        ops.extend((0..n).map(|i| Op::Del(prefix + i)));
        ops.extend((0..m).map(|j| Op::Add(prefix + j)));
    }
    ops.extend((0..suffix).map(|k| Op::Same(prefix + n + k, prefix + m + k)));
    ops
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn equal_texts_have_no_diff() {
        assert_eq!(unified_diff("a\nb\n", "a\nb\n", "x", "y"), "");
    }

    #[test]
    fn one_changed_line_with_context() {
        let old = "1\n2\n3\n4\n5\n6\n7\n8\n9\n";
        let new = "1\n2\n3\n4\nfive\n6\n7\n8\n9\n";
        assert_eq!(
            unified_diff(old, new, "a.dom", "a.dom (formatted)"),
            "--- a.dom\n+++ a.dom (formatted)\n@@ -2,7 +2,7 @@\n 2\n 3\n 4\n-5\n+five\n 6\n 7\n 8\n"
        );
    }

    #[test]
    fn distant_changes_make_two_hunks_and_near_ones_one() {
        let old: String = (1..=20).map(|i| format!("{i}\n")).collect();
        let new = old.replace("2\n", "two\n").replace("19\n", "nineteen\n");
        let d = unified_diff(&old, &new, "a", "b");
        assert_eq!(d.matches("@@ -").count(), 2, "{d}");
        let new = old.replace("5\n", "five\n").replace("11\n", "eleven\n");
        let d = unified_diff(&old, &new, "a", "b");
        assert_eq!(d.matches("@@ -").count(), 1, "{d}");
    }

    #[test]
    fn insertions_deletions_and_a_missing_newline() {
        assert_eq!(
            unified_diff("", "a\n", "x", "y"),
            "--- x\n+++ y\n@@ -0,0 +1,1 @@\n+a\n"
        );
        assert_eq!(
            unified_diff("a\nb", "a\nb\n", "x", "y"),
            "--- x\n+++ y\n@@ -1,2 +1,2 @@\n a\n-b\n\\ No newline at end of file\n+b\n"
        );
        assert_eq!(
            unified_diff("a\nb\nc\n", "a\nc\n", "x", "y"),
            "--- x\n+++ y\n@@ -1,3 +1,2 @@\n a\n-b\n c\n"
        );
    }

    #[test]
    fn huge_middles_are_replaced_whole() {
        let old: String = (0..3000).map(|i| format!("{i}\n")).collect();
        let new: String = (0..3000).map(|i| format!("{}\n", i * 7 % 3001)).collect();
        let d = unified_diff(&old, &new, "a", "b");
        assert!(d.lines().filter(|l| l.starts_with('-')).count() > 2000);
    }
}
