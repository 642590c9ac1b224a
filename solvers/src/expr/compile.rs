//! Binding symbols, constant folding, the affine analysis, and emission of the postfix program.

use super::eval::{LARGE_STACK, Op, Program, apply_bin, apply_call, apply_un};
use super::{Bin, Expr, Func, Node, Un};

/// What a symbol of an [`Expr`] stands for when it is compiled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Binding {
    /// The variable in slot `i` of the evaluation's input.
    Var(usize),
    /// A constant value.
    Const(f64),
}

/// How a folded subtree depends on the variables, from the narrowest class up. Each class is
/// decided soundly: a subtree is put in a class only when it certainly belongs to it.
#[derive(Debug, Clone, Copy, PartialEq, Eq, PartialOrd, Ord)]
pub(crate) enum Lin {
    /// No dependence on the variables.
    Const,
    /// `c0 + sum ci xi`.
    Affine,
    /// A polynomial in the variables (finite wherever they are).
    Poly,
    /// Anything else.
    General,
}

#[derive(Debug, Clone)]
enum F {
    C(f64),
    Var(usize),
    Unary(Un, usize),
    Binary(Bin, usize, usize),
    Call(Func, Vec<usize>),
}

struct Folder<'a> {
    expr: &'a Expr,
    bind: &'a [Binding],
    out: Vec<(F, Lin)>,
}

impl Expr {
    /// Binds each symbol (in the order of [`Expr::symbols`]) and compiles the program over
    /// `nvars` variable slots.
    ///
    /// # Panics
    /// When `bind` does not have one entry per symbol or a variable slot is `>= nvars`: a
    /// programmer error (the caller knows the symbols it bound).
    pub fn compile(&self, bind: &[Binding], nvars: usize) -> Program {
        assert_eq!(
            bind.len(),
            self.symbols().len(),
            "one binding per symbol of {:?}",
            self.source()
        );
        assert!(
            bind.iter().all(|b| match b {
                Binding::Var(i) => *i < nvars,
                Binding::Const(_) => true,
            }),
            "variable slot out of range"
        );
        let mut f = Folder {
            expr: self,
            bind,
            out: Vec::new(),
        };
        let root = f.fold(self.root());
        let lin = f.out[root].1;
        let mut ops = Vec::new();
        let mut depth = (0usize, 0usize);
        f.emit(root, &mut ops, &mut depth);
        let ops = peephole(ops);
        // the parser bounds the tree's depth, and so the stack's height
        assert!(
            depth.1 <= LARGE_STACK,
            "stack height {} of {:?}",
            depth.1,
            self.source()
        );
        Program {
            ops,
            nvars,
            depth: depth.1.max(1),
            lin,
        }
    }
}

impl Folder<'_> {
    fn push(&mut self, f: F, lin: Lin) -> usize {
        self.out.push((f, lin));
        self.out.len() - 1
    }

    fn cst(&mut self, x: f64) -> usize {
        self.push(F::C(x), Lin::Const)
    }

    fn as_const(&self, i: usize) -> Option<f64> {
        match self.out[i].0 {
            F::C(x) => Some(x),
            _ => None,
        }
    }

    fn lin(&self, i: usize) -> Lin {
        self.out[i].1
    }

    fn fold(&mut self, n: usize) -> usize {
        match &self.expr.nodes()[n] {
            Node::Num(x) => self.cst(*x),
            Node::Pi => self.cst(std::f64::consts::PI),
            Node::Sym(i) => match self.bind[*i] {
                Binding::Const(x) => self.cst(x),
                Binding::Var(v) => self.push(F::Var(v), Lin::Affine),
            },
            Node::Unary(op, a) => {
                let (op, a) = (*op, *a);
                let fa = self.fold(a);
                if let Some(x) = self.as_const(fa) {
                    return self.cst(apply_un(op, x));
                }
                let lin = if op == Un::Neg {
                    self.lin(fa)
                } else {
                    Lin::General
                };
                self.push(F::Unary(op, fa), lin)
            }
            Node::Binary(op, a, b) => {
                let (op, a, b) = (*op, *a, *b);
                let (fa, fb) = (self.fold(a), self.fold(b));
                self.binary(op, fa, fb)
            }
            Node::Call(f, args) => {
                let f = *f;
                let args: Vec<usize> = args.clone().into_iter().map(|a| self.fold(a)).collect();
                self.call(f, args)
            }
        }
    }

    fn binary(&mut self, op: Bin, a: usize, b: usize) -> usize {
        let (ca, cb) = (self.as_const(a), self.as_const(b));
        if let (Some(x), Some(y)) = (ca, cb) {
            return self.cst(apply_bin(op, x, y));
        }
        let (la, lb) = (self.lin(a), self.lin(b));
        let top = la.max(lb);
        let lin = match op {
            Bin::Add | Bin::Sub => {
                // x + 0, 0 + x, x - 0 are x (up to the sign of a zero result)
                if cb == Some(0.0) || (ca == Some(0.0) && op == Bin::Add) {
                    return if cb == Some(0.0) { a } else { b };
                }
                if ca == Some(0.0) {
                    return self.push(F::Unary(Un::Neg, b), lb);
                }
                top.max(Lin::Affine)
            }
            Bin::Mul => {
                let (c, other, lo) = match (ca, cb) {
                    (Some(c), _) => (Some(c), b, lb),
                    (_, Some(c)) => (Some(c), a, la),
                    _ => (None, a, la),
                };
                match c {
                    // 0 * p is 0 for a polynomial p: it is finite wherever the variables are
                    Some(c) if c == 0.0 && lo <= Lin::Poly => return self.cst(0.0),
                    Some(1.0) => return other,
                    Some(-1.0) => return self.push(F::Unary(Un::Neg, other), lo),
                    Some(_) => lo,
                    None if top <= Lin::Poly => Lin::Poly,
                    None => Lin::General,
                }
            }
            Bin::Div => match cb {
                Some(1.0) => return a,
                Some(c) if c != 0.0 => la,
                _ => Lin::General,
            },
            Bin::Pow => return self.power(a, b),
            _ => Lin::General,
        };
        self.push(F::Binary(op, a, b), lin)
    }

    /// `a ^ b` (also `pow(a, b)`), `a` not constant or `b` not constant.
    fn power(&mut self, a: usize, b: usize) -> usize {
        let la = self.lin(a);
        let lin = match self.as_const(b) {
            Some(0.0) => return self.cst(1.0),
            Some(1.0) => return a,
            Some(n) if n.fract() == 0.0 && (0.0..=64.0).contains(&n) && la <= Lin::Poly => {
                Lin::Poly
            }
            _ => Lin::General,
        };
        self.push(F::Binary(Bin::Pow, a, b), lin)
    }

    fn call(&mut self, f: Func, args: Vec<usize>) -> usize {
        let consts: Option<Vec<f64>> = args.iter().map(|a| self.as_const(*a)).collect();
        if let Some(c) = consts {
            return self.cst(fold_call(f, &c));
        }
        match f {
            Func::If => {
                if let Some(c) = self.as_const(args[0]) {
                    return if c.is_nan() {
                        self.cst(f64::NAN)
                    } else if c != 0.0 {
                        args[1]
                    } else {
                        args[2]
                    };
                }
            }
            Func::Pow => return self.power(args[0], args[1]),
            _ => {}
        }
        self.push(F::Call(f, args), Lin::General)
    }

    fn emit(&self, n: usize, ops: &mut Vec<Op>, depth: &mut (usize, usize)) {
        match &self.out[n].0 {
            F::C(x) => push(ops, depth, Op::Const(*x), 1),
            F::Var(v) => push(ops, depth, Op::Var(*v as u32), 1),
            F::Unary(op, a) => {
                self.emit(*a, ops, depth);
                let op = if *op == Un::Neg { Op::Neg } else { Op::Not };
                ops.push(op);
            }
            F::Binary(op, a, b) => {
                let (op, a, b) = (*op, *a, *b);
                if let Some(fused) = self.fused(op, a, b) {
                    let (operand, op) = fused;
                    self.emit(operand, ops, depth);
                    ops.push(op);
                    return;
                }
                self.emit(a, ops, depth);
                self.emit(b, ops, depth);
                let op = match op {
                    Bin::Add => Op::Add,
                    Bin::Sub => Op::Sub,
                    Bin::Mul => Op::Mul,
                    Bin::Div => Op::Div,
                    other => Op::Bin(other),
                };
                push(ops, depth, op, -1);
            }
            F::Call(f, args) => {
                self.emit(args[0], ops, depth);
                for (k, a) in args[1..].iter().enumerate() {
                    self.emit(*a, ops, depth);
                    // min and max of several arguments: pairwise
                    let pairwise = matches!(f, Func::Min | Func::Max);
                    if pairwise {
                        push(ops, depth, Op::Call(*f), -1);
                    } else if k + 2 == args.len() {
                        push(ops, depth, Op::Call(*f), -(args.len() as isize - 1));
                    }
                }
                if args.len() == 1 {
                    ops.push(Op::Call(*f));
                }
            }
        }
    }

    /// A binary operation with one constant operand as one instruction: `(operand, op)`.
    fn fused(&self, op: Bin, a: usize, b: usize) -> Option<(usize, Op)> {
        let (ca, cb) = (self.as_const(a), self.as_const(b));
        Some(match (op, ca, cb) {
            (Bin::Add, _, Some(c)) => (a, Op::AddC(c)),
            (Bin::Add, Some(c), _) => (b, Op::AddC(c)),
            (Bin::Sub, _, Some(c)) => (a, Op::AddC(-c)),
            (Bin::Sub, Some(c), _) => (b, Op::RSubC(c)),
            (Bin::Mul, _, Some(c)) => (a, Op::MulC(c)),
            (Bin::Mul, Some(c), _) => (b, Op::MulC(c)),
            (Bin::Div, _, Some(c)) => (a, Op::DivC(c)),
            (Bin::Div, Some(c), _) => (b, Op::RDivC(c)),
            (Bin::Pow, _, Some(2.0)) => (a, Op::Sq),
            (Bin::Pow, _, Some(3.0)) => (a, Op::Cube),
            (Bin::Pow, _, Some(n)) if n.fract() == 0.0 && n.abs() <= 1024.0 => {
                (a, Op::Powi(n as i32))
            }
            _ => return None,
        })
    }
}

/// Fuses `Var(i), MulC(c)` into `VarMulC(i, c)`, and that followed by `Add` or `Sub` into
/// `AddVarMulC` or `SubVarMulC` (sums of variables times parameters are the common terms of
/// force laws). Each fusion computes the same operations in the same order.
fn peephole(ops: Vec<Op>) -> Vec<Op> {
    let mut out: Vec<Op> = Vec::with_capacity(ops.len());
    for op in ops {
        let fused = match (out.last(), op) {
            (Some(&Op::Var(i)), Op::MulC(c)) => Some(Op::VarMulC(i, c)),
            (Some(&Op::VarMulC(i, c)), Op::Add) => Some(Op::AddVarMulC(i, c)),
            (Some(&Op::VarMulC(i, c)), Op::Sub) => Some(Op::SubVarMulC(i, c)),
            _ => None,
        };
        match fused {
            Some(f) => {
                out.pop();
                out.push(f);
            }
            None => out.push(op),
        }
    }
    out
}

/// Appends `op`, which changes the stack height by `delta`; tracks the height and its maximum.
fn push(ops: &mut Vec<Op>, depth: &mut (usize, usize), op: Op, delta: isize) {
    ops.push(op);
    depth.0 = depth.0.saturating_add_signed(delta);
    depth.1 = depth.1.max(depth.0);
}

/// A call on constant arguments (min and max of any count).
fn fold_call(f: Func, c: &[f64]) -> f64 {
    match f {
        Func::Min | Func::Max => c[1..].iter().fold(c[0], |acc, x| apply_call(f, &[acc, *x])),
        _ => apply_call(f, c),
    }
}
