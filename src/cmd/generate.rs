//! `porl generate`: write a generated domain family member as `.dom` text.

use miette::Result;

use crate::args::{Family, GenerateArgs};

pub fn run(a: GenerateArgs) -> Result<()> {
    let text = match a.family {
        Family::Rooms => porl::generate::rooms_domain(a.n)?,
    };
    super::emit(a.output.as_deref(), &text)
}
