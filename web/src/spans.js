// Span arithmetic between the server (UTF-8 byte offsets) and the editor (UTF-16 offsets).

/** Character (UTF-16) offset of a UTF-8 byte offset into `text`. */
export function byteToChar(text, byteOffset) {
  let bytes = 0;
  let i = 0;
  while (i < text.length && bytes < byteOffset) {
    const cp = text.codePointAt(i);
    bytes += cp < 0x80 ? 1 : cp < 0x800 ? 2 : cp < 0x10000 ? 3 : 4;
    i += cp > 0xffff ? 2 : 1;
  }
  return i;
}
