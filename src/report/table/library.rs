//! The library stage's summaries as `kinatlas build`, `info` and `verify` print them.

use std::fmt::Write;

use crate::library::build::BuildSummary;
use crate::library::build::ShardSetSummary;
use crate::library::info::LibraryInfo;
use crate::library::verify::VerifyReport;

impl BuildSummary {
    /// The summary as `kinatlas build` prints it.
    pub fn to_table(&self) -> String {
        let mut out = String::new();
        let _ = writeln!(
            out,
            "built {} (preset {}) in {:.1} s on {} threads: {} entries, {:.1} MB",
            self.file.display(),
            self.preset,
            self.seconds,
            self.threads,
            self.entries,
            self.bytes as f64 / 1e6
        );
        if let Some(s) = &self.shard {
            let _ = writeln!(
                out,
                "  shard {} of {}: entries {}..{}",
                s.index, s.count, s.first, s.end
            );
        }
        for f in &self.families {
            let _ = writeln!(out, "  {:<12} {:>10}", f.name, f.entries);
        }
        out
    }
}

impl ShardSetSummary {
    /// The summary as `kinatlas build --shards` prints it.
    pub fn to_table(&self) -> String {
        let mut out = String::new();
        let entries: usize = self.shards.iter().map(|s| s.entries).sum();
        let _ = writeln!(
            out,
            "built shard set {} in {:.1} s: {} shards, {entries} entries",
            self.manifest.display(),
            self.seconds,
            self.shards.len()
        );
        for s in &self.shards {
            let range = s
                .shard
                .as_ref()
                .map(|p| format!("{}/{} entries {}..{}", p.index, p.count, p.first, p.end))
                .unwrap_or_default();
            let _ = writeln!(
                out,
                "  {:<40} {range}, {:.1} MB",
                s.file.display(),
                s.bytes as f64 / 1e6
            );
        }
        out
    }
}

impl LibraryInfo {
    /// The summary as `kinatlas info` prints it.
    pub fn to_table(&self) -> String {
        let preset = self.preset["name"].as_str().unwrap_or("?");
        let mut out = String::new();
        let verified = if self.verified {
            "verified"
        } else {
            "not verified: run `kinatlas verify`"
        };
        let _ = writeln!(out, "library      {} ({verified})", self.file.display());
        let _ = writeln!(
            out,
            "format       v{} (kinatlas {})",
            self.format_version, self.kinatlas_version
        );
        let _ = writeln!(
            out,
            "size         {:.1} MB, built in {:.1} s",
            self.bytes as f64 / 1e6,
            self.build_seconds
        );
        let _ = writeln!(
            out,
            "preset       {preset}: {}",
            self.preset["description"].as_str().unwrap_or("")
        );
        let _ = writeln!(
            out,
            "descriptors  {} samples, {} harmonics:",
            self.samples, self.harmonics
        );
        for d in &self.descriptors {
            let _ = writeln!(out, "  {:<18} v{}  {} dims", d.name, d.version, d.dims);
        }
        if let Some(s) = &self.shard {
            let _ = writeln!(
                out,
                "shard        {} of {}: entries {}..{}",
                s.index, s.count, s.first, s.end
            );
        }
        if !self.shards.is_empty() {
            let _ = writeln!(out, "shard set    {} shards:", self.shards.len());
            for f in &self.shards {
                let _ = writeln!(out, "  {}", f.display());
            }
        }
        let _ = writeln!(out, "entries      {}", self.entries);
        for f in &self.families {
            let _ = writeln!(
                out,
                "  {:<12} {:>10}  {} v{}",
                f.name, f.entries, f.mechanism, f.version
            );
        }
        out
    }
}

impl VerifyReport {
    /// The report as `kinatlas verify` prints it.
    pub fn to_table(&self) -> String {
        let mut out = String::new();
        for c in &self.checks {
            let mark = if c.ok { "ok    " } else { "FAILED" };
            let _ = writeln!(out, "{mark}  {:<22} {}", c.name, c.detail);
        }
        let verdict = if self.ok { "verified" } else { "damaged" };
        let _ = writeln!(
            out,
            "{}: {verdict} ({} entries re-described, {:.1} s)",
            self.file.display(),
            self.sampled,
            self.seconds
        );
        out
    }
}
