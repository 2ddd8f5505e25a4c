// lipmotion completion bash|commands: the shell's completion script (or the list of command
// paths, for the man page), made from the program's own command and option tables, so that it
// never lists an option the program does not have. The build writes both (app/CMakeLists.txt).
#include <iostream>
#include <memory>
#include <string>
#include <vector>

#include "command.hpp"
#include "core/error.hpp"

namespace lipmotion::cli {
namespace {

// One command of the tree ("" for the program itself, "aam track" for a grouped one).
struct CommandTable {
  std::string path;
  std::vector<std::string> subcommands;
  std::vector<std::string> options;         // every spelling: -o --output
  std::vector<std::string> valued_options;  // those that take a value
};

void collect(const CLI::App& app, const std::string& path, std::vector<CommandTable>& tables) {
  CommandTable table{path, {}, {}, {}};
  const auto subcommands = app.get_subcommands([](const CLI::App*) { return true; });
  for (const CLI::App* sub : subcommands) table.subcommands.push_back(sub->get_name());
  for (const CLI::Option* option : app.get_options([](const CLI::Option* o) { return o->nonpositional(); })) {
    std::vector<std::string> spellings;
    for (const std::string& name : option->get_snames()) spellings.push_back("-" + name);
    for (const std::string& name : option->get_lnames()) spellings.push_back("--" + name);
    table.options.insert(table.options.end(), spellings.begin(), spellings.end());
    if (option->get_expected_max() != 0)
      table.valued_options.insert(table.valued_options.end(), spellings.begin(), spellings.end());
  }
  tables.push_back(table);
  for (const CLI::App* sub : subcommands)
    collect(*sub, path.empty() ? sub->get_name() : path + " " + sub->get_name(), tables);
}

std::string joined(const std::vector<std::string>& words) {
  std::string text;
  for (const std::string& word : words) text += (text.empty() ? "" : " ") + word;
  return text;
}

// The tables as a bash function: `_lipmotion_table PATH` sets subs, opts and valued.
void write_bash_tables(const std::vector<CommandTable>& tables, std::ostream& out) {
  out << "_lipmotion_table() {\n  case \"$1\" in\n";
  for (const CommandTable& t : tables)
    out << "    \"" << t.path << "\") subs=\"" << joined(t.subcommands) << "\" opts=\"" << joined(t.options)
        << "\" valued=\" " << joined(t.valued_options) << " \" ;;\n";
  out << "    *) subs=\"\" opts=\"\" valued=\"\" ;;\n  esac\n}\n";
}

// Walks the words typed so far to the command they name, then completes a subcommand, an
// option, or (after an option that takes a value, or for a positional word) a file name.
constexpr const char* kBashCompleter = R"(_lipmotion() {
  local cur=${COMP_WORDS[COMP_CWORD]} prev=${COMP_WORDS[COMP_CWORD-1]}
  local path="" subs opts valued i word skip=0
  _lipmotion_table ""
  for ((i = 1; i < COMP_CWORD; i++)); do
    word=${COMP_WORDS[i]}
    if ((skip)); then skip=0; continue; fi
    if [[ $word == -* ]]; then
      [[ $valued == *" $word "* ]] && skip=1
      continue
    fi
    if [[ " $subs " == *" $word "* ]]; then
      path=${path:+$path }$word
      _lipmotion_table "$path"
    fi
  done
  if [[ $valued == *" $prev "* ]]; then
    COMPREPLY=($(compgen -f -- "$cur"))
  elif [[ $cur == -* ]]; then
    COMPREPLY=($(compgen -W "$opts" -- "$cur"))
  elif [[ -n $subs ]]; then
    COMPREPLY=($(compgen -W "$subs" -- "$cur"))
  else
    COMPREPLY=($(compgen -f -- "$cur"))
  fi
}
complete -o filenames -F _lipmotion lipmotion
)";

Runner setup(CLI::App& app) {
  auto format = std::make_shared<std::string>();
  app.add_option("format", *format, "bash: the completion script; commands: every command path, one a line")
      ->required()
      ->check(CLI::IsMember({"bash", "commands"}));
  CLI::App* root = &app;
  while (root->get_parent() != nullptr) root = root->get_parent();
  return [format, root]() {
    std::vector<CommandTable> tables;
    collect(*root, "", tables);
    if (*format == "commands") {
      for (const CommandTable& t : tables)
        if (!t.path.empty() && t.subcommands.empty() && t.path != "completion") std::cout << t.path << '\n';
    } else {
      std::cout << "# bash completion for lipmotion, made by `lipmotion completion bash`\n";
      write_bash_tables(tables, std::cout);
      std::cout << kBashCompleter;
    }
    std::cout.flush();
    if (!std::cout) throw Error("standard output: write failed");
  };
}

const bool registered = register_command("completion", setup);

}  // namespace
}  // namespace lipmotion::cli
