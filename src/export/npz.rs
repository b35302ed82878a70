//! The compact binary export (`porl export --format npz`): the flat model of
//! the JSON export as NumPy arrays in an uncompressed `.npz` (a zip of
//! `.npy` files), which `numpy.load` reads without porl.
//!
//! Outcomes are stored once per distinct `(p, reward, terminal)`, in the
//! tables `kind_p`, `kind_reward` and `kind_terminal`, and each outcome names
//! its kind: a move's outcomes differ only in where they lead. The arrays:
//!
//! - `states` (`N × V`, `u8`/`u16`/`u32`): value indices, one row per valid
//!   state, in the order of the JSON export;
//! - `start_state` (`u32`), `start_p` (`f64`): the start distribution;
//! - `offsets` (`N·|A| + 1`, `u32`, or `u64` past 2^32 outcomes): the outcomes of (state `s`, action `a`)
//!   are `offsets[s·|A| + a] .. offsets[s·|A| + a + 1]`;
//! - `next` (`u32`): the next state's index, `4294967295` where the JSON
//!   export has `null` (an outcome that leaves the state space: a door);
//! - `kind` (`u8`/`u16`/`u32`): the outcome's row in the `kind_*` tables;
//! - `meta.json`: the domain, variable and action names (read it with
//!   `json.loads(npz["meta.json"])`).
//!
//! The outcomes are computed once and kept in memory (within the memory
//! budget: 8 bytes an outcome), since a `.npy` header states its length
//! before its data; then the arrays are written one after another.

use std::collections::HashMap;
use std::io::Write;

use super::{Explicit, Failure};
use crate::context::Context;
use crate::error::Error;
use crate::model::{Compiled, Outcome};

/// Write the `.npz` export of `cm` to `w`, within the
/// context's limits, telling its progress how many states it has read.
pub fn write_npz<W: Write>(cm: &Compiled, w: &mut W, ctx: &Context) -> Result<(), Error> {
    write(cm, w, ctx).map_err(|e| e.into_error("the npz export"))
}

/// An outcome's kind, its `f64`s by their bits so that they hash.
type Kind = (u64, u64, bool);

fn kind_of(o: &Outcome) -> Kind {
    (o.p.to_bits(), o.reward.to_bits(), o.terminal)
}

/// The narrowest unsigned type that holds values up to `max`.
fn width(max: u64) -> (&'static str, usize) {
    if max <= u64::from(u8::MAX) {
        ("|u1", 1)
    } else if max <= u64::from(u16::MAX) {
        ("<u2", 2)
    } else {
        ("<u4", 4)
    }
}

fn put(out: &mut Vec<u8>, x: u64, bytes: usize) {
    out.extend_from_slice(&x.to_le_bytes()[..bytes]);
}

/// Write the archive: `meta.json`, the states, the start distribution, the
/// outcome kinds and the transitions, in that order.
fn write<W: Write>(cm: &Compiled, w: &mut W, ctx: &Context) -> Result<(), Failure> {
    let ex = Explicit::new(cm, ctx)?;
    ctx.progress().phase("export", ex.states.len() as u64);
    let n = ex.states.len();
    if n as u64 >= u64::from(u32::MAX) {
        return Err(Failure::Io(std::io::Error::other(format!(
            "it holds under 2^32 states, and this domain has {n}: use --format json or drn"
        ))));
    }
    let tr = Transitions::read(cm, &ex, ctx)?;
    let mut z = Zip::new(w);
    z.entry("meta.json", |z| z.write(meta(cm).as_bytes()))?;
    write_states(&mut z, cm, &ex)?;
    write_start(&mut z, cm, &ex, ctx)?;
    tr.write_kinds(&mut z)?;
    tr.write_columns(&mut z)?;
    z.finish()?;
    Ok(())
}

/// `states`: the value indices of every valid state, in the narrowest type
/// that holds every variable's values.
fn write_states<W: Write>(z: &mut Zip<'_, W>, cm: &Compiled, ex: &Explicit) -> Result<(), Failure> {
    let m = &cm.model;
    let max_value = m
        .vars
        .iter()
        .map(|v| v.labels.len() as u64)
        .max()
        .unwrap_or(1);
    let (vdescr, vbytes) = width(max_value.saturating_sub(1));
    let (n, nvars) = (ex.states.len(), m.vars.len());
    z.npy("states", vdescr, &[n as u64, nvars as u64], |z| {
        let mut buf = Vec::with_capacity(1 << 16);
        for &s in &ex.states {
            for v in cm.space.values(s) {
                put(&mut buf, u64::from(v), vbytes);
            }
            if buf.len() >= 1 << 16 {
                z.write(&buf)?;
                buf.clear();
            }
        }
        z.write(&buf)
    })
}

/// `start_state` and `start_p`: the start distribution, by export index.
fn write_start<W: Write>(
    z: &mut Zip<'_, W>,
    cm: &Compiled,
    ex: &Explicit,
    ctx: &Context,
) -> Result<(), Failure> {
    let start = cm.start_states(ctx)?;
    z.npy("start_state", "<u4", &[start.len() as u64], |z| {
        for (s, _) in &start {
            z.write(&(ex.dense(*s) as u32).to_le_bytes())?;
        }
        Ok(())
    })?;
    z.npy("start_p", "<f8", &[start.len() as u64], |z| {
        for (_, p) in &start {
            z.write(&p.to_le_bytes())?;
        }
        Ok(())
    })
}

/// Every outcome of the flat model, read in one pass and kept in memory:
/// a `u32` next state and a `u32` kind per outcome, an offset per
/// (state, action).
struct Transitions {
    /// The distinct `(p, reward, terminal)`, in order of first use.
    table: Vec<(f64, f64, bool)>,
    /// Where the outcomes of each (state, action) start, and the total.
    offsets: Vec<u64>,
    /// Each outcome's next state (export index), `u32::MAX` for a door.
    nexts: Vec<u32>,
    /// Each outcome's row in `table`.
    kind_ids: Vec<u32>,
}

impl Transitions {
    /// Read the outcomes of every state of `ex`, within the memory budget,
    /// telling the context's progress how many states are read.
    fn read(cm: &Compiled, ex: &Explicit, ctx: &Context) -> Result<Transitions, Failure> {
        let n = ex.states.len();
        let actions = cm.num_actions();
        let pairs = n * actions;
        let estimate = (pairs as u128 + 1) * 8 + pairs as u128 * 4 * 8;
        ctx.reserve("the npz export's arrays", estimate)?;
        let mut kinds: HashMap<Kind, u32> = HashMap::new();
        let mut tr = Transitions {
            table: Vec::new(),
            offsets: Vec::with_capacity(pairs + 1),
            nexts: Vec::with_capacity(pairs * 4),
            kind_ids: Vec::with_capacity(pairs * 4),
        };
        tr.offsets.push(0);
        let mut outs = Vec::new();
        for (k, &s) in ex.states.iter().enumerate() {
            for a in 0..actions {
                cm.outcomes_into(s, a, &mut outs);
                for o in &outs {
                    let table = &mut tr.table;
                    let id = *kinds.entry(kind_of(o)).or_insert_with(|| {
                        table.push((o.p, o.reward, o.terminal));
                        (table.len() - 1) as u32
                    });
                    tr.kind_ids.push(id);
                    // As in the JSON export: no next state only through a door.
                    tr.nexts
                        .push(o.next.map_or(u32::MAX, |t| ex.dense(t) as u32));
                }
                tr.offsets.push(tr.nexts.len() as u64);
            }
            if k % 4096 == 4095 {
                ctx.progress().advance(4096);
            }
        }
        ctx.progress().advance(n as u64 % 4096);
        Ok(tr)
    }

    /// `kind_p`, `kind_reward` and `kind_terminal`: the outcome kinds.
    fn write_kinds<W: Write>(&self, z: &mut Zip<'_, W>) -> Result<(), Failure> {
        let table = &self.table;
        z.npy("kind_p", "<f8", &[table.len() as u64], |z| {
            table.iter().try_for_each(|t| z.write(&t.0.to_le_bytes()))
        })?;
        z.npy("kind_reward", "<f8", &[table.len() as u64], |z| {
            table.iter().try_for_each(|t| z.write(&t.1.to_le_bytes()))
        })?;
        z.npy("kind_terminal", "|b1", &[table.len() as u64], |z| {
            table.iter().try_for_each(|t| z.write(&[u8::from(t.2)]))
        })
    }

    /// `offsets`, `next` and `kind`: the transitions.
    fn write_columns<W: Write>(&self, z: &mut Zip<'_, W>) -> Result<(), Failure> {
        let total = self.nexts.len() as u64;
        let (odescr, obytes) = if total <= ZIP32 {
            ("<u4", 4)
        } else {
            ("<u8", 8)
        };
        let (kdescr, kbytes) = width(self.table.len().saturating_sub(1) as u64);
        z.npy("offsets", odescr, &[self.offsets.len() as u64], |z| {
            column(z, &self.offsets, obytes)
        })?;
        z.npy("next", "<u4", &[total], |z| column(z, &self.nexts, 4))?;
        z.npy("kind", kdescr, &[total], |z| {
            column(z, &self.kind_ids, kbytes)
        })
    }
}

/// The names of `meta.json`.
fn meta(cm: &Compiled) -> String {
    let m = &cm.model;
    serde_json::json!({
        "domain": m.name,
        "variables": m.vars.iter().map(|v| serde_json::json!({
            "name": v.name,
            "values": v.labels,
        })).collect::<Vec<_>>(),
        "actions": m.actions.iter().map(|a| a.name.as_str()).collect::<Vec<_>>(),
        "null_next": u32::MAX,
    })
    .to_string()
}

/// The bytes of an export that do not grow with the states: `meta.json`,
/// and per entry its zip records and `.npy` header.
pub(super) fn overhead(cm: &Compiled) -> u64 {
    const ENTRIES: u64 = 10;
    meta(cm).len() as u64 + ENTRIES * (30 + 16 + 46 + 2 * 16 + 128) + 22
}

/// Write `xs` as little-endian integers of `bytes` bytes each.
fn column<W: Write, T: Copy + Into<u64>>(
    z: &mut Zip<'_, W>,
    xs: &[T],
    bytes: usize,
) -> Result<(), Failure> {
    let mut buf = Vec::with_capacity(1 << 16);
    for chunk in xs.chunks(1 << 14) {
        buf.clear();
        for &x in chunk {
            put(&mut buf, x.into(), bytes);
        }
        z.write(&buf)?;
    }
    Ok(())
}

/// CRC-32 (IEEE), as zip stores it.
struct Crc {
    table: [u32; 256],
}

impl Crc {
    fn new() -> Crc {
        let mut table = [0u32; 256];
        for (i, t) in table.iter_mut().enumerate() {
            let mut c = i as u32;
            for _ in 0..8 {
                c = if c & 1 == 1 {
                    0xEDB8_8320 ^ (c >> 1)
                } else {
                    c >> 1
                };
            }
            *t = c;
        }
        Crc { table }
    }

    fn update(&self, crc: u32, bytes: &[u8]) -> u32 {
        let mut c = !crc;
        for &b in bytes {
            c = self.table[((c ^ u32::from(b)) & 0xFF) as usize] ^ (c >> 8);
        }
        !c
    }
}

/// One finished entry, for the central directory.
struct Entry {
    name: String,
    crc: u32,
    size: u64,
    offset: u64,
}

/// A zip archive of stored (uncompressed) entries written in one pass:
/// each entry's CRC and size follow it in a data descriptor.
struct Zip<'w, W: Write> {
    w: &'w mut W,
    crc: Crc,
    at: u64,
    entries: Vec<Entry>,
    /// The entry being written: its CRC and size so far.
    current: (u32, u64),
}

/// Zip without its 64-bit extension: sizes and offsets below 4 GiB.
const ZIP32: u64 = u32::MAX as u64;

impl<'w, W: Write> Zip<'w, W> {
    fn new(w: &'w mut W) -> Self {
        Zip {
            w,
            crc: Crc::new(),
            at: 0,
            entries: Vec::new(),
            current: (0, 0),
        }
    }

    fn raw(&mut self, bytes: &[u8]) -> Result<(), Failure> {
        self.w.write_all(bytes)?;
        self.at += bytes.len() as u64;
        Ok(())
    }

    /// Bytes of the current entry.
    fn write(&mut self, bytes: &[u8]) -> Result<(), Failure> {
        self.current.0 = self.crc.update(self.current.0, bytes);
        self.current.1 += bytes.len() as u64;
        self.raw(bytes)
    }

    fn too_big(what: &str) -> Failure {
        Failure::Io(std::io::Error::other(format!(
            "it is past 4 GiB at {what}, which needs zip's 64-bit extension: \
             use --format json or drn"
        )))
    }

    /// One entry named `name`, its bytes written by `fill`.
    fn entry(
        &mut self,
        name: &str,
        fill: impl FnOnce(&mut Self) -> Result<(), Failure>,
    ) -> Result<(), Failure> {
        let offset = self.at;
        if offset > ZIP32 {
            return Err(Self::too_big(name));
        }
        let mut h = Vec::with_capacity(30 + name.len());
        h.extend_from_slice(&0x0403_4b50u32.to_le_bytes());
        h.extend_from_slice(&20u16.to_le_bytes()); // version needed
        h.extend_from_slice(&8u16.to_le_bytes()); // flags: data descriptor
        h.extend_from_slice(&0u16.to_le_bytes()); // stored
        h.extend_from_slice(&0u16.to_le_bytes()); // time
        h.extend_from_slice(&0x21u16.to_le_bytes()); // date: 1980-01-01
        h.extend_from_slice(&[0; 12]); // crc and sizes: in the descriptor
        h.extend_from_slice(&(name.len() as u16).to_le_bytes());
        h.extend_from_slice(&0u16.to_le_bytes());
        h.extend_from_slice(name.as_bytes());
        self.raw(&h)?;
        self.current = (0, 0);
        fill(self)?;
        let (crc, size) = self.current;
        if size > ZIP32 {
            return Err(Self::too_big(name));
        }
        let mut d = Vec::with_capacity(16);
        d.extend_from_slice(&0x0807_4b50u32.to_le_bytes());
        d.extend_from_slice(&crc.to_le_bytes());
        d.extend_from_slice(&(size as u32).to_le_bytes());
        d.extend_from_slice(&(size as u32).to_le_bytes());
        self.raw(&d)?;
        self.entries.push(Entry {
            name: name.to_string(),
            crc,
            size,
            offset,
        });
        Ok(())
    }

    /// One `.npy` array `name.npy` of dtype `descr` and `shape`, its data
    /// (little-endian, C order) written by `fill`.
    fn npy(
        &mut self,
        name: &str,
        descr: &str,
        shape: &[u64],
        fill: impl FnOnce(&mut Self) -> Result<(), Failure>,
    ) -> Result<(), Failure> {
        let dims: Vec<String> = shape.iter().map(u64::to_string).collect();
        let shape = if dims.len() == 1 {
            format!("({},)", dims[0])
        } else {
            format!("({})", dims.join(", "))
        };
        let mut header =
            format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
        // Magic (6), version (2), length (2), header, newline: to 64 bytes.
        let unpadded = 10 + header.len() + 1;
        header.push_str(&" ".repeat(unpadded.next_multiple_of(64) - unpadded));
        header.push('\n');
        self.entry(&format!("{name}.npy"), |z| {
            z.write(b"\x93NUMPY\x01\x00")?;
            z.write(&(header.len() as u16).to_le_bytes())?;
            z.write(header.as_bytes())?;
            fill(z)
        })
    }

    /// The central directory and its end record.
    fn finish(mut self) -> Result<(), Failure> {
        let start = self.at;
        let entries = std::mem::take(&mut self.entries);
        for e in &entries {
            let mut c = Vec::with_capacity(46 + e.name.len());
            c.extend_from_slice(&0x0201_4b50u32.to_le_bytes());
            c.extend_from_slice(&20u16.to_le_bytes()); // made by
            c.extend_from_slice(&20u16.to_le_bytes()); // needed
            c.extend_from_slice(&8u16.to_le_bytes());
            c.extend_from_slice(&0u16.to_le_bytes());
            c.extend_from_slice(&0u16.to_le_bytes());
            c.extend_from_slice(&0x21u16.to_le_bytes());
            c.extend_from_slice(&e.crc.to_le_bytes());
            c.extend_from_slice(&(e.size as u32).to_le_bytes());
            c.extend_from_slice(&(e.size as u32).to_le_bytes());
            c.extend_from_slice(&(e.name.len() as u16).to_le_bytes());
            c.extend_from_slice(&[0; 8]); // extra, comment, disk, internal
            c.extend_from_slice(&0u32.to_le_bytes()); // external attributes
            c.extend_from_slice(&(e.offset as u32).to_le_bytes());
            c.extend_from_slice(e.name.as_bytes());
            self.raw(&c)?;
        }
        let size = self.at - start;
        if self.at > ZIP32 {
            return Err(Self::too_big("the central directory"));
        }
        let mut end = Vec::with_capacity(22);
        end.extend_from_slice(&0x0605_4b50u32.to_le_bytes());
        end.extend_from_slice(&[0; 4]); // disks
        end.extend_from_slice(&(entries.len() as u16).to_le_bytes());
        end.extend_from_slice(&(entries.len() as u16).to_le_bytes());
        end.extend_from_slice(&(size as u32).to_le_bytes());
        end.extend_from_slice(&(start as u32).to_le_bytes());
        end.extend_from_slice(&0u16.to_le_bytes());
        self.raw(&end)?;
        self.w.flush()?;
        Ok(())
    }
}
