//! Strongly connected components, without recursion: the regions of a
//! variable (spec §4) and of every HEXQ level are the SCCs of a graph that
//! can have a million nodes (a 1000×1000 grid), far deeper than any stack.

/// A directed graph on `0..n` in compressed rows, built from an edge list.
pub(crate) struct Graph {
    start: Vec<usize>,
    targets: Vec<u32>,
}

impl Graph {
    /// The graph on `n` nodes with these edges (duplicates allowed).
    pub fn new(n: usize, edges: &[(u32, u32)]) -> Graph {
        let mut start = vec![0usize; n + 1];
        for &(a, _) in edges {
            start[a as usize + 1] += 1;
        }
        for k in 0..n {
            start[k + 1] += start[k];
        }
        let mut fill = start.clone();
        let mut targets = vec![0u32; edges.len()];
        for &(a, b) in edges {
            targets[fill[a as usize]] = b;
            fill[a as usize] += 1;
        }
        Graph { start, targets }
    }

    fn len(&self) -> usize {
        self.start.len() - 1
    }

    fn out(&self, v: usize) -> &[u32] {
        &self.targets[self.start[v]..self.start[v + 1]]
    }

    /// The strongly connected components, each a list of nodes, by Tarjan's
    /// algorithm with an explicit stack.
    pub fn sccs(&self) -> Vec<Vec<u32>> {
        const UNSEEN: u32 = u32::MAX;
        let n = self.len();
        let mut index = vec![UNSEEN; n];
        let mut low = vec![0u32; n];
        let mut on_stack = vec![false; n];
        let mut stack: Vec<u32> = Vec::new();
        // (node, position of the next out-edge to follow)
        let mut call: Vec<(u32, usize)> = Vec::new();
        let mut next_index = 0u32;
        let mut out = Vec::new();
        for root in 0..n {
            if index[root] != UNSEEN {
                continue;
            }
            call.push((root as u32, 0));
            index[root] = next_index;
            low[root] = next_index;
            next_index += 1;
            stack.push(root as u32);
            on_stack[root] = true;
            while let Some(&mut (v, ref mut pos)) = call.last_mut() {
                let v = v as usize;
                let edges = self.out(v);
                if *pos < edges.len() {
                    let w = edges[*pos] as usize;
                    *pos += 1;
                    if index[w] == UNSEEN {
                        index[w] = next_index;
                        low[w] = next_index;
                        next_index += 1;
                        stack.push(w as u32);
                        on_stack[w] = true;
                        call.push((w as u32, 0));
                    } else if on_stack[w] {
                        low[v] = low[v].min(index[w]);
                    }
                    continue;
                }
                call.pop();
                if let Some(&(parent, _)) = call.last() {
                    let p = parent as usize;
                    low[p] = low[p].min(low[v]);
                }
                if low[v] == index[v] {
                    let mut comp = Vec::new();
                    loop {
                        let w = stack.pop().expect("v is on the stack");
                        on_stack[w as usize] = false;
                        comp.push(w);
                        if w as usize == v {
                            break;
                        }
                    }
                    out.push(comp);
                }
            }
        }
        out
    }
}

/// The regions of a graph on `0..n` (spec §4): its strongly connected
/// components, restricted to the nodes `keep` accepts, each sorted, empty
/// ones dropped, ordered by their smallest node; with the region of every
/// node (`None` for a node `keep` rejects).
pub(crate) fn regions(
    n: usize,
    edges: &[(u32, u32)],
    keep: impl Fn(u32) -> bool,
) -> (Vec<Vec<u32>>, Vec<Option<usize>>) {
    let mut comps: Vec<Vec<u32>> = Graph::new(n, edges)
        .sccs()
        .into_iter()
        .map(|c| {
            let mut vs: Vec<u32> = c.into_iter().filter(|&v| keep(v)).collect();
            vs.sort_unstable();
            vs
        })
        .filter(|c| !c.is_empty())
        .collect();
    comps.sort();
    let mut region_of = vec![None; n];
    for (r, c) in comps.iter().enumerate() {
        for &v in c {
            region_of[v as usize] = Some(r);
        }
    }
    (comps, region_of)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn sorted(mut c: Vec<Vec<u32>>) -> Vec<Vec<u32>> {
        for x in &mut c {
            x.sort_unstable();
        }
        c.sort();
        c
    }

    #[test]
    fn small_graph() {
        // 0 <-> 1 -> 2 -> 3 -> 2, 4 alone.
        let g = Graph::new(5, &[(0, 1), (1, 0), (1, 2), (2, 3), (3, 2)]);
        assert_eq!(sorted(g.sccs()), vec![vec![0, 1], vec![2, 3], vec![4]]);
    }

    #[test]
    fn a_long_chain_does_not_overflow_the_stack() {
        // A path of a million nodes, closed into one cycle: one component,
        // found on a thread with a small stack.
        let n = 1_000_000u32;
        let mut edges: Vec<(u32, u32)> = (0..n - 1).map(|v| (v, v + 1)).collect();
        edges.push((n - 1, 0));
        let comps = std::thread::Builder::new()
            .stack_size(64 * 1024)
            .spawn(move || Graph::new(n as usize, &edges).sccs())
            .unwrap()
            .join()
            .unwrap();
        assert_eq!(comps.len(), 1);
        assert_eq!(comps[0].len(), n as usize);
    }

    #[test]
    fn an_open_grid_is_one_component() {
        // A 300×300 open grid with moves both ways.
        let w = 300u32;
        let mut edges = Vec::new();
        for y in 0..w {
            for x in 0..w {
                let v = y * w + x;
                if x + 1 < w {
                    edges.push((v, v + 1));
                    edges.push((v + 1, v));
                }
                if y + 1 < w {
                    edges.push((v, v + w));
                    edges.push((v + w, v));
                }
            }
        }
        let comps = Graph::new((w * w) as usize, &edges).sccs();
        assert_eq!(comps.len(), 1);
    }
}
