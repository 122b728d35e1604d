//! Which candidate sampling covers coupler-curve shape space better for the same count:
//! the Halton sequence or a full grid? For random four-bar coupler curves (not in either
//! set), prints the distance to the nearest entry's descriptor, per descriptor kind.
//! Smaller is better coverage.
//!
//! cargo run --release --example sampling_study -- [--grid 10] [--queries 2000] [--seed 7]

#[path = "common.rs"]
mod common;

use clap::Parser;
use common::{median, quantile, random_four_bar};
use kinatlas::library::candidates::{index_vectors, vector_range, VECTOR_LEN};
use kinatlas::library::family::{Family, FourBarFamily, Generated, Sampling};
use kinatlas::library::index::KdIndex;
use kinatlas::numeric::rng::SplitMix64;
use kinatlas::shape::curve::Curve;
use kinatlas::shape::descriptor::{DescriptorKind, DescriptorOptions};
use rayon::prelude::*;

fn vectors(
    family: &FourBarFamily,
    candidates: usize,
    options: &DescriptorOptions,
) -> Vec<[f32; VECTOR_LEN]> {
    let per: Vec<Vec<[f32; VECTOR_LEN]>> = (0..candidates)
        .into_par_iter()
        .map(|i| {
            family
                .generate(i)
                .iter()
                .filter_map(|g| index_vectors(g, options))
                .collect()
        })
        .collect();
    per.into_iter().flatten().collect()
}

/// Halton against grid sampling of coupler-curve shape space.
#[derive(Parser)]
struct Args {
    /// Grid points per axis of the five parameters (`grid^5` candidates in each set).
    #[arg(long, default_value_t = 10)]
    grid: usize,
    /// Random coupler curves looked up.
    #[arg(long, default_value_t = 2000)]
    queries: usize,
    /// Seed of the curves.
    #[arg(long, default_value_t = 7)]
    seed: u64,
}

fn main() -> anyhow::Result<()> {
    let Args {
        grid: per_axis,
        queries,
        seed,
    } = Args::parse();
    let options = DescriptorOptions {
        samples: 256,
        harmonics: 5,
    };
    let candidates = per_axis.pow(5);
    let family = |sampling| FourBarFamily {
        curves: usize::MAX,
        max_link_ratio: 5.0,
        coupler_region: [-1.0, -1.5, 2.0, 1.5],
        sampling,
    };
    let sets = [
        (
            "halton",
            vectors(&family(Sampling::Halton), candidates, &options),
        ),
        (
            "grid",
            vectors(&family(Sampling::Grid(per_axis)), candidates, &options),
        ),
    ];
    let mut rng = SplitMix64::new(seed);
    let mut query_vectors = Vec::new();
    while query_vectors.len() < queries {
        let m = random_four_bar(&mut rng, 5.0);
        for c in m.circuits(256) {
            if let Ok(curve) = Curve::closed(c.points) {
                if let Some(v) = index_vectors(
                    &Generated {
                        params: vec![],
                        class: None,
                        curve,
                    },
                    &options,
                ) {
                    query_vectors.push(v);
                }
            }
        }
    }
    query_vectors.truncate(queries);
    println!("{candidates} candidates each ({per_axis}^5 grid), {queries} random coupler curves as queries");
    println!("nearest-entry distance of unit-normalized descriptors (median / 90th percentile):");
    println!(
        "{:<18} {:>22} {:>22}",
        "descriptor",
        format!("halton ({} curves)", sets[0].1.len()),
        format!("grid ({} curves)", sets[1].1.len())
    );
    for kind in DescriptorKind::ALL {
        let range = vector_range(kind);
        let mut row = format!("{:<18}", kind.name());
        for (_, set) in &sets {
            let flat: Vec<f32> = set
                .iter()
                .flat_map(|v| v[range.clone()].iter().copied())
                .collect();
            let index = KdIndex::build(kind, &flat)?;
            let mut d: Vec<f64> = query_vectors
                .iter()
                .map(|q| {
                    index
                        .nearest(&q[range.clone()], 1)
                        .map(|n| n[0].distance as f64)
                })
                .collect::<Result<_, _>>()?;
            row += &format!(" {:>13.4} / {:>6.4}", median(&mut d), quantile(&mut d, 0.9));
        }
        println!("{row}");
    }
    Ok(())
}
