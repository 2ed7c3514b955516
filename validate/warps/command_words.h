#pragma once
/// The command string is split into arguments by warpcheck itself, never by a shell (a shell
/// runs only when the user writes one, `sh -c '…'`). The rule, a subset of the POSIX shell's:
///   - words are separated by unquoted blanks (space, tab, newline);
///   - '…' quotes everything up to the next ' literally;
///   - "…" quotes up to the next unescaped "; inside, a backslash escapes only " and \ ;
///   - outside quotes, a backslash makes the next character literal;
///   - no globbing, no variables, no command substitution, no redirection: `*`, `$`, `|`, `>`
///     are ordinary characters.
/// wordexp(3) with WRDE_NOCMD was not used: it still expands variables, `~` and globs, so the
/// arguments a program gets would depend on the environment and on the files present.
///
/// After splitting, placeholders are replaced inside every word (quoted or not), so a path with
/// blanks stays one argument: {base_exr} {target_json} {out} {base} {target} {pair} {dataset}
/// (kCommandPlaceholders). `{{` and `}}` are literal braces; any other `{…}` or a lone brace is an
/// InputError (exit 2) naming it.
#include <map>
#include <string>
#include <vector>

namespace warpcheck {

/// The placeholders of a command, in the order documented.
inline constexpr const char* kCommandPlaceholders[] = {"base_exr", "target_json", "out",    "base",
                                                       "target",   "pair",        "dataset"};

/// The words of `command` by the rule above. InputError naming `--command` for an unterminated
/// quote, a trailing backslash or an empty command.
std::vector<std::string> splitCommandLine(const std::string& command);

/// `word` with its placeholders replaced by `values` (name → text). InputError naming
/// `--command` for a name not in kCommandPlaceholders or a lone brace.
std::string expandPlaceholders(const std::string& word,
                               const std::map<std::string, std::string>& values);

}  // namespace warpcheck
