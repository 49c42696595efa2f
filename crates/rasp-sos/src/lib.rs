//! Sum-of-squares programming on the Clarabel interior-point solver, with
//! exact rational certificates.
//!
//! Build an [`SosProgram`] from decision variables (free scalars,
//! polynomials with unknown coefficients, SOS polynomials), affine
//! polynomial expressions ([`LinPoly`]) and constraints ("is SOS",
//! coefficientwise equality, scalar `>=`/`==`, the S-procedure), solve it
//! numerically ([`SosProgram::solve`]), then round the answer to an exact
//! [`Certificate`] ([`SosProgram::certify`]) that [`verify`] re-checks from
//! scratch in rational arithmetic.
//!
//! ```
//! use rasp_poly::{Poly, q_int};
//! use rasp_sos::{LinPoly, SosProgram, SolveOptions, CertifyOptions, verify};
//! // 2x^4 + 2x^3 y - x^2 y^2 + 5y^4 is SOS.
//! let x = Poly::var(2, 0);
//! let y = Poly::var(2, 1);
//! let p = x.pow(4).scale(&q_int(2)) + (x.pow(3) * &y).scale(&q_int(2))
//!     - x.pow(2) * y.pow(2) + y.pow(4).scale(&q_int(5));
//! let mut prog = SosProgram::new(2);
//! prog.add_sos("p", LinPoly::known(p)).unwrap();
//! let sol = prog.solve(&SolveOptions::default()).unwrap();
//! let cert = prog.certify(&sol, &CertifyOptions::default()).unwrap();
//! verify(&cert).unwrap();
//! ```

// Links the BLAS/LAPACK routines Clarabel's SDP path calls.
use rasp_lapack as _;

mod certificate;
mod certify;
mod cone;
mod eig;
mod error;
mod exact;
mod expr;
mod face;
pub mod ldl;
mod matrix;
mod moments;
pub mod newton;
mod program;
pub mod psd;
mod solution;
mod solve;
mod sprocedure;
mod standard;
mod zeros;

pub use certificate::{
    CertExpr, CertGram, CertLinPoly, CertPolyEq, CertScalar, CertSos, CertTerm, CertValue, CertVar,
    Certificate, FORMAT, JsonError, VerifyError, verify,
};
pub use certify::{AttemptError, CertifyOptions, NumericalOnly};
pub use cone::GramCone;
pub use error::SosError;
pub use expr::{LinExpr, LinPoly, Var};
pub use face::{BoundaryCertificate, FACE_ROUNDS, FaceError, FaceOptions, FaceReport};
pub use moments::ExtractError;
pub use program::{GramId, PolyVar, ScalarKind, Sense, SosId, SosProgram, SosVar};
pub use rasp_poly::{Poly, Q};
pub use solution::{Attempt, SdpSize, Solution, Status};
pub use solve::{
    DirectSolver, FAER_FROM_SIDE, Margin, Progress, ProgressEvent, SdpForm, SolveOptions,
};
pub use sprocedure::{Domain, DomainOptions, SProcedure};
