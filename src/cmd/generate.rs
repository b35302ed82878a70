//! `porl generate`: write a generated domain as `.dom` text.

use miette::Result;

use crate::args::{Family, GenerateArgs};

pub fn run(a: GenerateArgs) -> Result<()> {
    let text = match a.family {
        Family::Rooms => {
            let n = u32::try_from(a.n).map_err(|_| porl::Error::Generate {
                what: format!(
                    "{} rooms do not fit: a grid side may be at most 1000 cells",
                    a.n
                ),
                help: "ask for fewer rooms".to_string(),
            })?;
            porl::generate::rooms_domain(n)?
        }
        Family::Tidy => porl::generate::tidy_domain(a.n)?,
    };
    super::emit(a.output.as_deref(), &text)
}
