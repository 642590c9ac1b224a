//! Lexer and Pratt parser for [`Expr`].

use super::{
    Bin, Expr, ExprError, ExprErrorKind, Func, MAX_DEPTH, MAX_NODES, Node, Span, Symbol, Un, column,
};

#[derive(Debug, Clone, PartialEq)]
enum Tok {
    Num(f64),
    Ident(String),
    Plus,
    Minus,
    Star,
    Slash,
    Caret,
    LParen,
    RParen,
    Comma,
    Lt,
    Le,
    Gt,
    Ge,
    EqEq,
    Ne,
    AndAnd,
    OrOr,
    Bang,
    End,
}

impl Tok {
    fn describe(&self) -> String {
        match self {
            Tok::Num(x) => format!("the number {x}"),
            Tok::Ident(s) => format!("the name {s:?}"),
            Tok::End => "the end of the expression".into(),
            t => format!("'{}'", t.text()),
        }
    }

    fn text(&self) -> &'static str {
        match self {
            Tok::Plus => "+",
            Tok::Minus => "-",
            Tok::Star => "*",
            Tok::Slash => "/",
            Tok::Caret => "^",
            Tok::LParen => "(",
            Tok::RParen => ")",
            Tok::Comma => ",",
            Tok::Lt => "<",
            Tok::Le => "<=",
            Tok::Gt => ">",
            Tok::Ge => ">=",
            Tok::EqEq => "==",
            Tok::Ne => "!=",
            Tok::AndAnd => "&&",
            Tok::OrOr => "||",
            Tok::Bang => "!",
            _ => "",
        }
    }

    /// Binding powers `(left, right)` of an infix operator.
    fn infix(&self) -> Option<(u8, u8, Bin)> {
        Some(match self {
            Tok::OrOr => (1, 2, Bin::Or),
            Tok::AndAnd => (3, 4, Bin::And),
            Tok::Lt => (5, 6, Bin::Lt),
            Tok::Le => (5, 6, Bin::Le),
            Tok::Gt => (5, 6, Bin::Gt),
            Tok::Ge => (5, 6, Bin::Ge),
            Tok::EqEq => (5, 6, Bin::Eq),
            Tok::Ne => (5, 6, Bin::Ne),
            Tok::Plus => (7, 8, Bin::Add),
            Tok::Minus => (7, 8, Bin::Sub),
            Tok::Star => (9, 10, Bin::Mul),
            Tok::Slash => (9, 10, Bin::Div),
            // right-associative, tighter than a prefix operator
            Tok::Caret => (14, 13, Bin::Pow),
            _ => return None,
        })
    }
}

/// Binding power of a prefix operator's operand.
const PREFIX_BP: u8 = 11;

fn error(src: &str, kind: ExprErrorKind, span: Span, message: impl Into<String>) -> ExprError {
    ExprError {
        kind,
        span,
        column: column(src, span.start),
        message: message.into(),
    }
}

fn lex(src: &str) -> Result<Vec<(Tok, Span)>, ExprError> {
    let b = src.as_bytes();
    let mut out = Vec::new();
    let mut i = 0;
    while i < b.len() {
        let c = b[i];
        let start = i;
        if c.is_ascii_whitespace() {
            i += 1;
            continue;
        }
        let tok =
            if c.is_ascii_digit() || (c == b'.' && b.get(i + 1).is_some_and(u8::is_ascii_digit)) {
                i = number_end(src, i)?;
                let text = &src[start..i];
                let span = Span { start, end: i };
                match text.parse::<f64>() {
                    Ok(x) if x.is_finite() => Tok::Num(x),
                    Ok(_) => {
                        return Err(error(
                            src,
                            ExprErrorKind::Syntax,
                            span,
                            format!("the number {text} is out of range"),
                        ));
                    }
                    Err(_) => {
                        return Err(error(
                            src,
                            ExprErrorKind::Syntax,
                            span,
                            format!("malformed number {text:?}"),
                        ));
                    }
                }
            } else if c.is_ascii_alphabetic() || c == b'_' {
                while i < b.len() && (b[i].is_ascii_alphanumeric() || b[i] == b'_') {
                    i += 1;
                }
                Tok::Ident(src[start..i].to_string())
            } else {
                let two = b.get(i + 1).copied();
                let (t, n) = match (c, two) {
                    (b'*', Some(b'*')) => (Tok::Caret, 2),
                    (b'<', Some(b'=')) => (Tok::Le, 2),
                    (b'>', Some(b'=')) => (Tok::Ge, 2),
                    (b'=', Some(b'=')) => (Tok::EqEq, 2),
                    (b'!', Some(b'=')) => (Tok::Ne, 2),
                    (b'&', Some(b'&')) => (Tok::AndAnd, 2),
                    (b'|', Some(b'|')) => (Tok::OrOr, 2),
                    (b'+', _) => (Tok::Plus, 1),
                    (b'-', _) => (Tok::Minus, 1),
                    (b'*', _) => (Tok::Star, 1),
                    (b'/', _) => (Tok::Slash, 1),
                    (b'^', _) => (Tok::Caret, 1),
                    (b'(', _) => (Tok::LParen, 1),
                    (b')', _) => (Tok::RParen, 1),
                    (b',', _) => (Tok::Comma, 1),
                    (b'<', _) => (Tok::Lt, 1),
                    (b'>', _) => (Tok::Gt, 1),
                    (b'!', _) => (Tok::Bang, 1),
                    _ => {
                        let ch = src[i..].chars().next().unwrap_or('?');
                        let span = Span {
                            start: i,
                            end: i + ch.len_utf8(),
                        };
                        let hint = match ch {
                            '=' => ": write == for a comparison",
                            '&' => ": write && for 'and'",
                            '|' => ": write || for 'or'",
                            _ => "",
                        };
                        return Err(error(
                            src,
                            ExprErrorKind::Syntax,
                            span,
                            format!("unexpected character {ch:?}{hint}"),
                        ));
                    }
                };
                i += n;
                t
            };
        out.push((tok, Span { start, end: i }));
    }
    out.push((
        Tok::End,
        Span {
            start: src.len(),
            end: src.len(),
        },
    ));
    Ok(out)
}

/// End of a number starting at `i`: digits, an optional fraction, an optional exponent.
fn number_end(src: &str, mut i: usize) -> Result<usize, ExprError> {
    let b = src.as_bytes();
    let start = i;
    let digits = |i: &mut usize| {
        while *i < b.len() && b[*i].is_ascii_digit() {
            *i += 1;
        }
    };
    digits(&mut i);
    if i < b.len() && b[i] == b'.' {
        i += 1;
        digits(&mut i);
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        let d0 = j;
        digits(&mut j);
        if j == d0 {
            let span = Span { start, end: j };
            return Err(error(
                src,
                ExprErrorKind::Syntax,
                span,
                format!(
                    "malformed number {:?}: the exponent has no digits",
                    &src[start..j]
                ),
            ));
        }
        i = j;
    }
    Ok(i)
}

struct Parser<'a> {
    src: &'a str,
    toks: Vec<(Tok, Span)>,
    pos: usize,
    nodes: Vec<Node>,
    depth: Vec<usize>,
    symbols: Vec<Symbol>,
    nest: usize,
}

pub(super) fn parse(src: &str) -> Result<Expr, ExprError> {
    let toks = lex(src)?;
    let mut p = Parser {
        src,
        toks,
        pos: 0,
        nodes: Vec::new(),
        depth: Vec::new(),
        symbols: Vec::new(),
        nest: 0,
    };
    if p.peek() == &Tok::End {
        return Err(p.err_here(ExprErrorKind::Syntax, "empty expression"));
    }
    let root = p.expr(0)?;
    if p.peek() != &Tok::End {
        let what = p.peek().describe();
        return Err(p.err_here(
            ExprErrorKind::Syntax,
            format!("unexpected {what} after a complete expression (a missing operator?)"),
        ));
    }
    Ok(Expr {
        source: src.to_string(),
        nodes: p.nodes,
        root,
        symbols: p.symbols,
    })
}

impl Parser<'_> {
    fn peek(&self) -> &Tok {
        &self.toks[self.pos].0
    }

    fn span(&self) -> Span {
        self.toks[self.pos].1
    }

    fn bump(&mut self) -> (Tok, Span) {
        let t = self.toks[self.pos].clone();
        if self.pos + 1 < self.toks.len() {
            self.pos += 1;
        }
        t
    }

    fn err_here(&self, kind: ExprErrorKind, message: impl Into<String>) -> ExprError {
        error(self.src, kind, self.span(), message)
    }

    fn push(&mut self, node: Node, span: Span) -> Result<usize, ExprError> {
        let d = 1 + match &node {
            Node::Unary(_, a) => self.depth[*a],
            Node::Binary(_, a, b) => self.depth[*a].max(self.depth[*b]),
            Node::Call(_, args) => args.iter().map(|a| self.depth[*a]).max().unwrap_or(0),
            _ => 0,
        };
        if d > MAX_DEPTH || self.nodes.len() >= MAX_NODES {
            return Err(error(
                self.src,
                ExprErrorKind::TooComplex,
                span,
                format!(
                    "the expression is too complex (at most {MAX_NODES} terms nested at most {MAX_DEPTH} deep)"
                ),
            ));
        }
        self.nodes.push(node);
        self.depth.push(d);
        Ok(self.nodes.len() - 1)
    }

    fn expr(&mut self, min_bp: u8) -> Result<usize, ExprError> {
        self.nest += 1;
        // a level of nesting costs up to three frames (parenthesis, operator, prefix)
        if self.nest > 3 * MAX_DEPTH {
            return Err(self.err_here(
                ExprErrorKind::TooComplex,
                format!("the expression is nested more than {MAX_DEPTH} deep"),
            ));
        }
        let mut lhs = self.prefix()?;
        while let Some((l_bp, r_bp, op)) = self.peek().infix() {
            if l_bp < min_bp {
                break;
            }
            let (_, span) = self.bump();
            let rhs = self.expr(r_bp)?;
            lhs = self.push(Node::Binary(op, lhs, rhs), span)?;
        }
        self.nest -= 1;
        Ok(lhs)
    }

    fn prefix(&mut self) -> Result<usize, ExprError> {
        let (tok, span) = self.bump();
        match tok {
            Tok::Num(x) => self.push(Node::Num(x), span),
            Tok::Minus => {
                let a = self.expr(PREFIX_BP)?;
                self.push(Node::Unary(Un::Neg, a), span)
            }
            Tok::Plus => self.expr(PREFIX_BP),
            Tok::Bang => {
                let a = self.expr(PREFIX_BP)?;
                self.push(Node::Unary(Un::Not, a), span)
            }
            Tok::LParen => {
                let inner = self.expr(0)?;
                if self.peek() != &Tok::RParen {
                    let what = self.peek().describe();
                    return Err(self.err_here(
                        ExprErrorKind::Syntax,
                        format!(
                            "expected ')' to close the '(' at column {}, found {what}",
                            column(self.src, span.start)
                        ),
                    ));
                }
                self.bump();
                Ok(inner)
            }
            Tok::Ident(name) => self.name(name, span),
            t => {
                let what = t.describe();
                Err(error(
                    self.src,
                    ExprErrorKind::Syntax,
                    span,
                    format!("expected a number, a name or '(', found {what}"),
                ))
            }
        }
    }

    /// A name: a function call, the constant `pi`, or a symbol.
    fn name(&mut self, name: String, span: Span) -> Result<usize, ExprError> {
        if self.peek() == &Tok::LParen {
            let Some(f) = Func::by_name(&name) else {
                return Err(error(
                    self.src,
                    ExprErrorKind::UnknownFunction,
                    span,
                    format!(
                        "unknown function {name:?} (functions: {})",
                        Expr::function_names().join(", ")
                    ),
                ));
            };
            return self.call(f, &name, span);
        }
        if Func::by_name(&name).is_some() {
            return Err(error(
                self.src,
                ExprErrorKind::Arity,
                span,
                format!("{name} is a function: call it as {name}(...)"),
            ));
        }
        if name == "pi" {
            return self.push(Node::Pi, span);
        }
        let i = match self.symbols.iter().position(|s| s.name == name) {
            Some(i) => i,
            None => {
                self.symbols.push(Symbol {
                    name,
                    span,
                    column: column(self.src, span.start),
                });
                self.symbols.len() - 1
            }
        };
        self.push(Node::Sym(i), span)
    }

    fn call(&mut self, f: Func, name: &str, span: Span) -> Result<usize, ExprError> {
        let open = self.bump().1;
        let mut args = Vec::new();
        if self.peek() != &Tok::RParen {
            loop {
                args.push(self.expr(0)?);
                match self.peek() {
                    Tok::Comma => {
                        self.bump();
                    }
                    Tok::RParen => break,
                    t => {
                        let what = t.describe();
                        return Err(self.err_here(
                            ExprErrorKind::Syntax,
                            format!(
                                "expected ',' or ')' in the call of {name} at column {}, found {what}",
                                column(self.src, open.start)
                            ),
                        ));
                    }
                }
            }
        }
        self.bump();
        let (lo, hi) = f.arity();
        if args.len() < lo || args.len() > hi {
            let want = match (lo, hi) {
                (a, b) if a == b => format!("{a}"),
                (a, _) => format!("at least {a}"),
            };
            return Err(error(
                self.src,
                ExprErrorKind::Arity,
                span,
                format!("{name} takes {want} argument(s), given {}", args.len()),
            ));
        }
        self.push(Node::Call(f, args), span)
    }
}

impl Expr {
    pub(crate) fn nodes(&self) -> &[Node] {
        &self.nodes
    }

    pub(crate) fn root(&self) -> usize {
        self.root
    }
}
