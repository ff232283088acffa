# Your fork's reports as a CI artifact (GitHub Actions). Builds bauv, runs the tests and writes
# the report of every study file under studies/ into reports/ with .ci/reports, the script that
# .ci/run also runs, then uploads reports/ as the artifact "reports" (Actions, the run's page,
# Artifacts). Publishing to GitHub Pages is optional: set the repository variable
# PUBLISH_REPORTS to "true" (Settings, Secrets and variables, Actions, Variables) and choose
# "GitHub Actions" as the source under Settings, Pages; pushes to the default branch then
# deploy the reports with an index page (.ci/site).
name: reports

on:
  push:
  pull_request:
  workflow_dispatch:

permissions:
  contents: read

concurrency:
  group: reports-${{ github.ref }}
  cancel-in-progress: true

jobs:
  reports:
    runs-on: ubuntu-latest
    timeout-minutes: 120
    steps:
      - uses: actions/checkout@v4
      - name: Rust toolchain
        run: |
          rustup toolchain install stable --profile minimal
          rustup default stable
          rustc --version
      - name: Cache cargo downloads and the build
        uses: actions/cache@v4
        with:
          path: |
            ~/.cargo/registry
            ~/.cargo/git
            target
          key: cargo-${{ runner.os }}-${{ hashFiles('Cargo.lock') }}
          restore-keys: cargo-${{ runner.os }}-
      - name: Build, test and write every study's report (.ci/reports)
        run: bash .ci/reports
      - name: Upload reports/
        uses: actions/upload-artifact@v4
        with:
          name: reports
          path: reports/
          if-no-files-found: error
      - name: Lay out the Pages site
        if: github.event_name == 'push' && github.ref_name == github.event.repository.default_branch && vars.PUBLISH_REPORTS == 'true'
        run: bash .ci/site _site
      - name: Upload the Pages site
        if: github.event_name == 'push' && github.ref_name == github.event.repository.default_branch && vars.PUBLISH_REPORTS == 'true'
        uses: actions/upload-pages-artifact@v3
        with:
          path: _site

  pages:
    needs: reports
    if: github.event_name == 'push' && github.ref_name == github.event.repository.default_branch && vars.PUBLISH_REPORTS == 'true'
    runs-on: ubuntu-latest
    permissions:
      pages: write
      id-token: write
    environment:
      name: github-pages
      url: ${{ steps.deployment.outputs.page_url }}
    steps:
      - name: Deploy to GitHub Pages
        id: deployment
        uses: actions/deploy-pages@v4
