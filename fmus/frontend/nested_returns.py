"""Functions that leave a loop by `return`, given to rumoca with the return written as a flag.

rumoca 0.10.2 refuses a return inside a for-loop ("a non-guarded nested return requires a
checked control-flow owner"): Modelica.Math.BooleanVectors.firstTrueIndex, which the MSL's
MultiSwitch blocks call, kept Blocks.Examples.RealNetwork1 from building.  Where a function's
algorithm ends with a for-loop whose body ends with `if cond then ... return; end if;`, and
that is the function's only return and only compound statements, the copy of the library
files rumoca is given has, in place and without a line added,

    protected Boolean fmus_returned = false; algorithm
      ...
      for i in ... loop if not fmus_returned then
        ...
        if cond then ... fmus_returned := true; end if;
      end if; end for;

the same function: once it has returned, the loop's later iterations do nothing, and nothing
follows the loop.  Any other shape is left as it is (and rumoca's message stands).
"""
from __future__ import annotations

from .source_index import SourceIndex, code_version

# The parse cache's key covers this module's code: a changed rewrite is a new flat model.
VERSION = code_version(__file__)

FLAG = "fmus_returned"
_COMPOUND = {"for", "while", "if", "when", "return", "break", "end", "elseif", "else", "then",
             "loop", "algorithm", "equation", "external", "annotation", "protected", "public"}


def rewrite(path: str, text: str) -> tuple[str, list]:
    """The text of the Modelica file `path` with the return of every function of the shape
    above written as a flag (the module's docstring), and the full names of those functions;
    (text, []) where there is none."""
    index = SourceIndex([])
    index._index(path, text)
    edits, rewritten = [], []
    for info in index.classes.values():
        if info.tokens[info.keyword].text != "function":
            continue
        found = _loop_return(info)
        if found is None:
            continue
        algorithm, loop, ret, end_for = (info.tokens[k] for k in found)
        edits += [(algorithm.start, algorithm.start, f"protected Boolean {FLAG} = false; "),
                  (loop.start + len("loop"), loop.start + len("loop"), f" if not {FLAG} then"),
                  (ret.start, ret.start + len("return"), f"{FLAG} := true"),
                  (end_for.start, end_for.start, "end if; ")]
        rewritten.append(info.name)
    for start, end, replacement in sorted(edits, reverse=True):
        text = text[:start] + replacement + text[end:]
    return text, rewritten


def _loop_return(info):
    """(indices of `algorithm`, the loop's `loop`, `return` and the loop's `end`) where the
    function's algorithm has the shape of the module's docstring, else None."""
    own = [k for k, _ in info.own_tokens()]
    words = [info.tokens[k].text for k in own]
    if words.count("algorithm") != 1 or words.count("return") != 1:
        return None
    a = words.index("algorithm")
    e = next((k for k in range(a + 1, len(words))   # at its annotation, external or end
              if words[k] in ("annotation", "external") and words[k - 1] == ";"), len(words))
    section = words[a + 1:e]
    # ... for HEADER loop BODY if COND then S return ; end if ; end for ;
    if section[-8:] != ["return", ";", "end", "if", ";", "end", "for", ";"]:
        return None
    keywords = [k for k, w in enumerate(section) if w in _COMPOUND]
    shape = [section[k] for k in keywords]
    if shape != ["for", "loop", "if", "then", "return", "end", "if", "end", "for"]:
        return None
    f, loop, i = keywords[:3]
    if f > 0 and section[f - 1] != ";" or section[i - 1] not in (";", "loop"):
        return None
    return own[a], own[a + 1 + loop], own[a + 1 + keywords[4]], own[a + 1 + keywords[7]]
