//! Library presets: readable TOML files in `library/presets/` that say which families a
//! library holds and how densely. The shipped presets are embedded in the binary.

use serde::{Deserialize, Serialize};

use crate::error::{Error, Result};
use crate::kinematics::linkage::SixBarKind;
use crate::library::family::{
    ArcFamily, CircleFamily, EllipseFamily, Family, FourBarFamily, FourBarPortionFamily,
    HyperbolaFamily, LineFamily, ParabolaFamily, SixBarFamily,
};
use crate::library::index::INDEX_HARMONICS;
use crate::shape::descriptor::DescriptorOptions;

/// The shipped presets: name and TOML text.
pub const SHIPPED: [(&str, &str); 3] = [
    ("tiny", include_str!("../../library/presets/tiny.toml")),
    (
        "default",
        include_str!("../../library/presets/default.toml"),
    ),
    ("large", include_str!("../../library/presets/large.toml")),
];

/// Descriptor settings of a preset.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DescriptorSettings {
    /// Arc-length samples per curve.
    pub samples: usize,
    /// Harmonics per descriptor (must be the index format's [`INDEX_HARMONICS`]).
    pub harmonics: usize,
}

/// What a library holds.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Preset {
    /// Short name.
    pub name: String,
    /// One line saying what the preset contains.
    pub description: String,
    /// Descriptor settings.
    pub descriptors: DescriptorSettings,
    /// The circle family, if present.
    pub circle: Option<CircleFamily>,
    /// The line-segment family, if present.
    pub line: Option<LineFamily>,
    /// Circular arcs, if present.
    pub arc: Option<ArcFamily>,
    /// Ellipses, if present.
    pub ellipse: Option<EllipseFamily>,
    /// Parabola arcs, if present.
    pub parabola: Option<ParabolaFamily>,
    /// Hyperbola arcs, if present.
    pub hyperbola: Option<HyperbolaFamily>,
    /// Four-bar coupler curves, if present.
    pub four_bar: Option<FourBarFamily>,
    /// Open portions of four-bar coupler curves, if present.
    pub four_bar_portions: Option<FourBarPortionFamily>,
    /// Stephenson III six-bar curves, if present.
    pub stephenson_iii: Option<SixBarFamily>,
    /// Watt I six-bar curves, if present.
    pub watt_i: Option<SixBarFamily>,
}

impl Preset {
    /// A shipped preset by name.
    pub fn named(name: &str) -> Result<Preset> {
        let (_, text) = SHIPPED.iter().find(|(n, _)| *n == name).ok_or_else(|| {
            let names: Vec<_> = SHIPPED.iter().map(|(n, _)| *n).collect();
            Error::InvalidOption(format!(
                "unknown preset `{}`: expected one of {}",
                crate::error::echo(name),
                names.join(", ")
            ))
        })?;
        Self::from_toml(text, &format!("library/presets/{name}.toml"))
    }

    /// Parses and validates a preset; `source` names it in errors.
    pub fn from_toml(text: &str, source: &str) -> Result<Preset> {
        let mut preset: Preset = toml::from_str(text).map_err(|e| Error::Input {
            file: source.into(),
            line: e.span().map(|s| text[..s.start].matches('\n').count() + 1),
            problem: e.message().to_string(),
        })?;
        // The section says which six-bar a family is.
        if let Some(f) = &mut preset.stephenson_iii {
            f.kind = SixBarKind::StephensonIii;
        }
        if let Some(f) = &mut preset.watt_i {
            f.kind = SixBarKind::WattI;
        }
        preset.validate()?;
        Ok(preset)
    }

    /// Checks every family's settings and the descriptor settings.
    pub fn validate(&self) -> Result<()> {
        self.descriptor_options().validate()?;
        if self.descriptors.harmonics != INDEX_HARMONICS {
            return Err(Error::InvalidOption(format!(
                "descriptors.harmonics must be {INDEX_HARMONICS} (the index format's), got {}",
                self.descriptors.harmonics
            )));
        }
        self.arc.as_ref().map_or(Ok(()), ArcFamily::validate)?;
        self.ellipse
            .as_ref()
            .map_or(Ok(()), EllipseFamily::validate)?;
        self.parabola
            .as_ref()
            .map_or(Ok(()), ParabolaFamily::validate)?;
        self.hyperbola
            .as_ref()
            .map_or(Ok(()), HyperbolaFamily::validate)?;
        self.four_bar
            .as_ref()
            .map_or(Ok(()), FourBarFamily::validate)?;
        for f in [&self.stephenson_iii, &self.watt_i].into_iter().flatten() {
            f.validate()?;
        }
        if self.families().is_empty() {
            return Err(Error::InvalidOption(format!(
                "preset `{}` has no families",
                self.name
            )));
        }
        Ok(())
    }

    /// The descriptor options every curve is described with.
    pub fn descriptor_options(&self) -> DescriptorOptions {
        DescriptorOptions {
            samples: self.descriptors.samples,
            harmonics: self.descriptors.harmonics,
        }
    }

    /// The families present, in library order.
    pub fn families(&self) -> Vec<&dyn Family> {
        let mut out: Vec<&dyn Family> = Vec::new();
        if let Some(f) = &self.circle {
            out.push(f);
        }
        if let Some(f) = &self.arc {
            out.push(f);
        }
        if let Some(f) = &self.line {
            out.push(f);
        }
        if let Some(f) = &self.ellipse {
            out.push(f);
        }
        if let Some(f) = &self.parabola {
            out.push(f);
        }
        if let Some(f) = &self.hyperbola {
            out.push(f);
        }
        if let Some(f) = &self.four_bar {
            out.push(f);
        }
        if let Some(f) = &self.four_bar_portions {
            out.push(f);
        }
        if let Some(f) = &self.stephenson_iii {
            out.push(f);
        }
        if let Some(f) = &self.watt_i {
            out.push(f);
        }
        out
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn shipped_presets_parse_and_hold_what_they_say() {
        for (name, _) in SHIPPED {
            let p = Preset::named(name).unwrap();
            assert_eq!(p.name, name);
            // The six simple families and the four-bars' two, and in the default and large
            // presets the two six-bar families.
            let six_bars = usize::from(name != "tiny") * 2;
            assert_eq!(p.families().len(), 8 + six_bars, "{name}");
        }
        assert!(Preset::named("default").unwrap().four_bar.unwrap().curves >= 1_000_000);
        assert!(Preset::named("large").unwrap().four_bar.unwrap().curves >= 10_000_000);
        assert!(Preset::named("huge").is_err());
    }

    #[test]
    fn bad_presets_name_the_line() {
        let text = "name = \"x\"\ndescription = \"\"\n[descriptors]\nsamples = 256\nharmonics = 5\n[arc]\nangle = 3\n";
        let err = Preset::from_toml(text, "p.toml").unwrap_err().to_string();
        assert!(
            err.contains("p.toml, line 7") && err.contains("angle"),
            "{err}"
        );
        let text = "name = \"x\"\ndescription = \"\"\n[descriptors]\nsamples = 256\nharmonics = 4\n[circle]\n";
        assert!(Preset::from_toml(text, "p.toml")
            .unwrap_err()
            .to_string()
            .contains("harmonics must be 5"));
    }
}
