// LTL in Spot's syntax for CodeMirror 6: a stream tokenizer (temporal operators, Boolean
// operators, constants, propositions coloured by kind) and byte-span → character conversion
// for server diagnostics (the server's spans are UTF-8 byte offsets).
// Owns the editor's language only; must not call the server.

import { StreamLanguage, HighlightStyle, syntaxHighlighting } from '@codemirror/language';
import { tags } from '@lezer/highlight';

/** name → 'uncontrollable' | 'controllable'; set from the scenario before (re)configuring. */
export const propKinds = new Map();

const ltl = {
  name: 'ltl',
  startState: () => ({ expectOperand: true }),
  token(stream, state) {
    if (stream.eatSpace()) return null;
    if (stream.match(/^(\/\/|#).*/)) return 'comment';
    if (stream.match(/^(->|=>|<->|<=>|&&|\|\||\/\\|\\\/)/)) { state.expectOperand = true; return 'operator'; }
    if (stream.match(/^(\[\]|<>)/)) { state.expectOperand = true; return 'keyword'; }
    if (stream.match(/^[!~&|^]/)) { state.expectOperand = true; return 'operator'; }
    if (stream.match(/^[()]/)) { state.expectOperand = stream.current() === '('; return 'paren'; }
    if (stream.match(/^"(?:[^"\\]|\\.)*"?/)) { state.expectOperand = false; return 'variableName'; }
    if (stream.match(/^[01](?![A-Za-z0-9_])/)) { state.expectOperand = false; return 'bool'; }
    // Spot's lexer: where an operand is expected, a leading F/G/X (not followed by a digit)
    // is a unary operator; where an operator is expected, a leading U/R/V/W/M is binary.
    if (state.expectOperand && stream.match(/^[FGX](?![0-9])/)) return 'keyword';
    if (!state.expectOperand && stream.match(/^[URVWM](?![0-9])/)) { state.expectOperand = true; return 'keyword'; }
    const w = stream.match(/^[A-Za-z_][A-Za-z0-9_]*/);
    if (w) {
      const word = w[0];
      if (/^(true|false)$/i.test(word)) { state.expectOperand = false; return 'bool'; }
      if (word === 'xor') { state.expectOperand = true; return 'operator'; }
      state.expectOperand = false;
      const kind = propKinds.get(word);
      return kind === 'uncontrollable' ? 'variableName' : kind === 'controllable' ? 'propertyName' : 'atom';
    }
    stream.next();
    return 'invalid';
  },
  tokenTable: { paren: tags.paren, bool: tags.bool, atom: tags.atom, invalid: tags.invalid },
};

export const ltlLanguage = StreamLanguage.define(ltl);

export const ltlHighlight = syntaxHighlighting(HighlightStyle.define([
  { tag: tags.keyword, class: 'tok-temporal' },
  { tag: tags.operator, class: 'tok-op' },
  { tag: tags.variableName, class: 'tok-uprop' },
  { tag: tags.propertyName, class: 'tok-cprop' },
  { tag: tags.atom, class: 'tok-prop' },
  { tag: tags.bool, class: 'tok-const' },
  { tag: tags.paren, class: 'tok-paren' },
  { tag: tags.comment, class: 'tok-comment' },
  { tag: tags.invalid, class: 'tok-const' },
]));

export { byteToChar } from './spans.js';
