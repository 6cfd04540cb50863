//! What a run leaves behind: `report.json` and the paper tables, SVG figures, the run page and
//! the HTML it is written with, and the atomic writing of all of them.

pub mod html;
pub mod outputs;
pub mod plot;
pub mod report;
pub mod report_page;
