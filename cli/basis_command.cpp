// btf basis: a contact sheet of a model's leading TensorTexture basis images.
#include <fmt/format.h>

#include <memory>

#include "cli/commands.h"
#include "fitting/basis_sheet.h"
#include "fitting/ttex.h"

namespace btf::cli {

namespace {

struct BasisOptions {
    std::string model, output;
    int rows = 8, columns = 8;
};

}  // namespace

void setup_basis(CLI::App& app, const GlobalOptions&) {
    auto o = std::make_shared<BasisOptions>();
    CLI::App* cmd = app.add_subcommand(
        "basis", "Contact sheet of the leading basis images (view factors down, light across)");
    cmd->add_option("--model", o->model, "Model file (.ttex)")->required();
    cmd->add_option("-o,--out,--output", o->output, "PNG to write")->required();
    cmd->add_option("--rows", o->rows, "View factors shown")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->add_option("--columns", o->columns, "Light factors shown")
        ->capture_default_str()
        ->check(CLI::PositiveNumber);
    cmd->callback([o] {
        const TensorTexture model = read_ttex(o->model);
        const ContactSheet sheet = basis_contact_sheet(model, o->rows, o->columns);
        write_contact_sheet(o->output, sheet);
        fmt::print("wrote {} ({}x{}: {} x {} basis images)\n", o->output, sheet.width, sheet.height,
                   std::min(o->rows, model.tucker.view_rank()),
                   std::min(o->columns, model.tucker.light_rank()));
    });
}

}  // namespace btf::cli
