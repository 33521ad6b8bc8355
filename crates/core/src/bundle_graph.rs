//! The bundle tree (thesis §4.1, Figures 2 and 3): which bundle each bundle came from.
//!
//! The camera bundle is split per tile into confined bundles; a confined bundle on a mirror
//! has a reflected child bundle, whose confined bundles are its children; a confined bundle
//! on a diffuse or glossy surface reads gather bundles (one per lattice node, see
//! [`crate::gather`]), whose shading points read deeper gathers in turn. Gather nodes are
//! shared by every bundle that reads them, so the tree is a directed acyclic graph.
//!
//! Recording is off unless asked for (`--bundle-graph FILE.dot`); it keeps at most
//! [`BundleGraph::limit`] nodes and says so in the file when it stopped. The file is sorted,
//! so it is the same on any number of threads — unless it was cut short, when which bundles
//! were kept depends on the order in which tiles finished.

use std::collections::{BTreeMap, BTreeSet};
use std::fmt::Write as _;
use std::sync::Mutex;

/// The kinds of bundle in the graph.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord)]
pub enum NodeKind {
    /// The camera's bundle through one tile.
    Camera,
    /// A confined bundle (its rays' first hit is one triangle or light).
    Confined,
    /// A reflected bundle from a mirror.
    Reflected,
    /// A gather bundle at a lattice node (or a point that gathers for itself).
    Gather,
}

impl NodeKind {
    fn style(self) -> &'static str {
        match self {
            NodeKind::Camera => "shape=box, style=filled, fillcolor=\"#dddddd\"",
            NodeKind::Confined => "shape=ellipse",
            NodeKind::Reflected => "shape=box, style=filled, fillcolor=\"#cfe3ff\"",
            NodeKind::Gather => "shape=hexagon, style=filled, fillcolor=\"#ffe7b3\"",
        }
    }
}

#[derive(Default)]
struct Data {
    nodes: BTreeMap<String, (NodeKind, String)>,
    edges: BTreeSet<(String, String)>,
    truncated: bool,
}

/// A recorder of the bundle graph of one render.
pub struct BundleGraph {
    data: Mutex<Data>,
    /// The most nodes recorded.
    pub limit: usize,
}

impl BundleGraph {
    /// An empty graph that keeps up to `limit` nodes.
    #[must_use]
    pub fn new(limit: usize) -> Self {
        Self {
            data: Mutex::new(Data::default()),
            limit,
        }
    }

    /// Records node `id` of `kind` with the label `label` gives (once; later calls keep the
    /// first label).
    pub fn node(&self, id: &str, kind: NodeKind, label: impl FnOnce() -> String) {
        let Ok(mut d) = self.data.lock() else { return };
        if d.nodes.contains_key(id) {
            return;
        }
        if d.nodes.len() >= self.limit {
            d.truncated = true;
            return;
        }
        d.nodes.insert(id.to_owned(), (kind, label()));
    }

    /// Records the edge from `parent` (when there is one) to `child`.
    pub fn edge(&self, parent: Option<&str>, child: &str) {
        let Some(p) = parent else { return };
        if let Ok(mut d) = self.data.lock() {
            if d.edges.len() < 8 * self.limit {
                d.edges.insert((p.to_owned(), child.to_owned()));
            } else {
                d.truncated = true;
            }
        }
    }

    /// Whether nodes were left out because the limit was reached.
    #[must_use]
    pub fn truncated(&self) -> bool {
        self.data.lock().map(|d| d.truncated).unwrap_or(false)
    }

    /// Counts of the recorded nodes per kind.
    #[must_use]
    pub fn counts(&self) -> BTreeMap<NodeKind, usize> {
        let mut out = BTreeMap::new();
        if let Ok(d) = self.data.lock() {
            for (kind, _) in d.nodes.values() {
                *out.entry(*kind).or_insert(0) += 1;
            }
        }
        out
    }

    /// The graph in Graphviz's DOT language.
    #[must_use]
    pub fn to_dot(&self) -> String {
        let Ok(d) = self.data.lock() else {
            return String::new();
        };
        let mut s = String::from("digraph bundles {\n  rankdir=LR;\n  node [fontsize=10];\n");
        if d.truncated {
            let _ = writeln!(
                s,
                "  // truncated: only the first {} bundles were kept (a larger scene or image than a graph can show)",
                self.limit
            );
        }
        let key: BTreeMap<&String, usize> =
            d.nodes.keys().enumerate().map(|(i, k)| (k, i)).collect();
        for (i, (kind, label)) in d.nodes.values().enumerate() {
            let _ = writeln!(
                s,
                "  n{i} [label=\"{}\", {}];",
                label.replace('"', "'").replace('\n', "\\n"),
                kind.style()
            );
        }
        for (a, b) in &d.edges {
            if let (Some(x), Some(y)) = (key.get(a), key.get(b)) {
                let _ = writeln!(s, "  n{x} -> n{y};");
            }
        }
        s.push_str("}\n");
        s
    }
}
