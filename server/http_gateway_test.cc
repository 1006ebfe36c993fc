// The HTTP gateway over a real MotionDbService and MotionStore: static
// files and path traversal, the token, error codes and HTTP statuses,
// body size limit, and API answers equal to the gRPC ones.
#include "server/http_gateway.h"

#include <atomic>
#include <chrono>
#include <filesystem>
#include <fstream>
#include <memory>
#include <string>
#include <thread>
#include <vector>

#include <gtest/gtest.h>
#include <grpcpp/grpcpp.h>
#include <httplib.h>
#include <nlohmann/json.hpp>

#include "index/motion_store.h"
#include "motiondb.grpc.pb.h"
#include "server/service.h"
#include "tests/test_util.h"

namespace motiondb {
namespace {

using nlohmann::json;

// Under ThreadSanitizer the gateway and the test's stub reach the service
// over loopback TCP: the in-process transport hands reply bytes between
// threads inside uninstrumented gRPC core, where TSan cannot see the
// hand-over, while a socket's write and read order them for it.
#if defined(__SANITIZE_THREAD__)
constexpr bool kOverTcp = true;
#else
constexpr bool kOverTcp = false;
#endif

void WriteFile(const std::string& path, const std::string& text) {
  std::ofstream out(path, std::ios::binary);
  out << text;
}

class HttpGatewayTest : public ::testing::Test {
 protected:
  void TearDown() override {
    http_.reset();
    if (server_ != nullptr) server_->Shutdown();
    server_.reset();
    service_.reset();
    store_.reset();
    std::error_code ec;
    if (!dir_.empty()) std::filesystem::remove_all(dir_, ec);
  }

  // A service (with `token`, if any) holding two synthetic motions, and the
  // gateway on a free loopback port.
  void Start(const std::string& token = "", int64_t max_body_bytes = int64_t{1} << 20) {
    dir_ = testing_util::MakeTempDir("motiondb-http-test");
    ASSERT_TRUE(MotionStore::Open(dir_ + "/db.sqlite", &store_).ok());
    for (const char* style : {"walk", "run", "wave"}) {
      IngestResult result;
      const Motion motion = testing_util::SynthMotion(style, 3.0, 7, style);
      ASSERT_TRUE(store_->Ingest(motion, std::string(style) + "-hash", IngestOptions(), &result)
                      .ok());
    }
    ServiceOptions options;
    options.token = token;
    options.fit_workers = 1;
    service_ = std::make_unique<MotionDbService>(store_.get(), options);
    grpc::ServerBuilder builder;
    int grpc_port = 0;
    if (kOverTcp)
      builder.AddListeningPort("127.0.0.1:0", grpc::InsecureServerCredentials(), &grpc_port);
    builder.RegisterService(service_.get());
    server_ = builder.BuildAndStart();  // else in-process channel only
    ASSERT_NE(server_, nullptr);
    std::filesystem::create_directories(dir_ + "/root/sub");
    WriteFile(dir_ + "/root/index.html", "<html>viewer</html>");
    WriteFile(dir_ + "/root/sub/page.js", "let x = 1;");
    WriteFile(dir_ + "/root/.hidden", "hidden");
    WriteFile(dir_ + "/secret.txt", "secret");
    HttpOptions http;
    http.static_dir = dir_ + "/root";
    http.max_body_bytes = max_body_bytes;
    if (kOverTcp) {
      grpc::ChannelArguments args;
      args.SetMaxReceiveMessageSize(-1);
      auto channel = grpc::CreateCustomChannel("127.0.0.1:" + std::to_string(grpc_port),
                                               grpc::InsecureChannelCredentials(), args);
      http_ = std::make_unique<HttpGateway>(channel, store_.get(), http);
      stub_ = v1::MotionDb::NewStub(channel);
    } else {
      http_ = std::make_unique<HttpGateway>(server_.get(), store_.get(), http);
      stub_ = v1::MotionDb::NewStub(server_->InProcessChannel(grpc::ChannelArguments()));
    }
    ASSERT_TRUE(http_->Start("127.0.0.1", 0, &port_).ok());
    client_ = std::make_unique<httplib::Client>("127.0.0.1", port_);
    WaitAsLongAsASanitizerNeeds(client_.get());
  }

  // httplib's client gives up after 5 s without an answer; an extend under
  // TSan on a loaded host takes longer than that. The tests check answers,
  // not latency, so a client waits up to ctest's own timeout.
  static void WaitAsLongAsASanitizerNeeds(httplib::Client* client) {
    client->set_read_timeout(std::chrono::seconds(600));
    client->set_write_timeout(std::chrono::seconds(600));
  }

  httplib::Headers Auth(const std::string& token) {
    return token.empty() ? httplib::Headers() : httplib::Headers{{"Authorization", "Bearer " + token}};
  }

  // Status and the JSON error code ("" when the body is no error object).
  void ExpectError(const httplib::Result& res, int status, const std::string& code) {
    ASSERT_TRUE(res) << "no response";
    EXPECT_EQ(res->status, status) << res->body;
    const json body = json::parse(res->body, nullptr, false);
    ASSERT_TRUE(body.is_object()) << res->body;
    EXPECT_EQ(body["error"]["code"], code) << res->body;
    EXPECT_TRUE(body["error"]["message"].is_string()) << res->body;
  }

  std::string dir_;
  std::unique_ptr<MotionStore> store_;
  std::unique_ptr<MotionDbService> service_;
  std::unique_ptr<grpc::Server> server_;
  std::unique_ptr<HttpGateway> http_;
  std::unique_ptr<httplib::Client> client_;
  std::unique_ptr<v1::MotionDb::Stub> stub_;
  int port_ = 0;
};

TEST_F(HttpGatewayTest, ServesStaticFilesAndNothingOutsideTheirFolder) {
  Start();
  auto res = client_->Get("/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->body, "<html>viewer</html>");
  EXPECT_EQ(res->get_header_value("Content-Type"), "text/html; charset=utf-8");
  res = client_->Get("/sub/page.js");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
  EXPECT_EQ(res->body, "let x = 1;");
  for (const char* path : {"/../secret.txt", "/%2e%2e/secret.txt", "/sub/../../secret.txt",
                           "/sub/%2E%2E/%2E%2E/secret.txt", "/..%2fsecret.txt", "//secret.txt",
                           "/.hidden", "/sub/", "/sub", "/missing.html", "/api/unknown",
                           "/index.html%00.js", "/sub\\..\\..\\secret.txt"}) {
    SCOPED_TRACE(path);
    ExpectError(client_->Get(path), 404, "NOT_FOUND");
  }
}

TEST_F(HttpGatewayTest, TheTokenGuardsEveryApiCall) {
  Start("s3cret");
  for (const std::string& token : {std::string(), std::string("wrong")}) {
    SCOPED_TRACE("token '" + token + "'");
    ExpectError(client_->Get("/api/motions", Auth(token)), 401, "UNAUTHENTICATED");
    ExpectError(client_->Get("/api/motions/walk", Auth(token)), 401, "UNAUTHENTICATED");
    ExpectError(client_->Get("/api/motions/nope", Auth(token)), 401, "UNAUTHENTICATED");
    ExpectError(client_->Get("/api/motions/walk/frames", Auth(token)), 401, "UNAUTHENTICATED");
    ExpectError(client_->Get("/api/motions/walk/recording", Auth(token)), 401,
                "UNAUTHENTICATED");
    // The token is checked before the body, as in gRPC.
    ExpectError(client_->Post("/api/query", Auth(token), "{bad json", "application/json"), 401,
                "UNAUTHENTICATED");
    ExpectError(client_->Post("/api/query", Auth(token), R"({"motion": "walk"})",
                              "application/json"),
                401, "UNAUTHENTICATED");
  }
  ExpectError(client_->Get("/api/motions", {{"Authorization", "Bearer s3cre\x01t"}}), 401,
              "UNAUTHENTICATED");
  auto res = client_->Get("/api/motions", Auth("s3cret"));
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  res = client_->Post("/api/query", Auth("s3cret"), R"({"motion": "walk"})", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  // The page itself carries no data.
  res = client_->Get("/");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
}

TEST_F(HttpGatewayTest, ErrorsCarryTheGrpcCodeAndAFittingStatus) {
  Start();
  auto query = [this](const std::string& body) {
    return client_->Post("/api/query", body, "application/json");
  };
  ExpectError(query(R"({"motion": "walk", "weights": {"head": -1}})"), 400, "INVALID_ARGUMENT");
  ExpectError(query(R"({"motion": "walk", "weights": {"tail": 1}})"), 400, "INVALID_ARGUMENT");
  ExpectError(query(R"({"motion": "walk", "weights": {"head": "x"}})"), 400, "INVALID_ARGUMENT");
  ExpectError(query(R"({"motion": "walk", "weights": [1]})"), 400, "INVALID_ARGUMENT");
  ExpectError(query(R"({"motion": "walk", "k": 0})"), 400, "INVALID_ARGUMENT");
  ExpectError(query(R"({"motion": "walk", "k": 1.5})"), 400, "INVALID_ARGUMENT");
  ExpectError(query(R"({"motion": "walk", "colour": 1})"), 400, "INVALID_ARGUMENT");
  ExpectError(query(R"({"motion": "walk", "mirror": 1})"), 400, "INVALID_ARGUMENT");
  ExpectError(query(R"({"motion": "walk", "tempo_invariant": "yes"})"), 400, "INVALID_ARGUMENT");
  ExpectError(query(R"({"k": 3})"), 400, "INVALID_ARGUMENT");
  ExpectError(query("not json"), 400, "INVALID_ARGUMENT");
  ExpectError(query(R"({"motion": "nope"})"), 404, "NOT_FOUND");
  ExpectError(client_->Get("/api/motions/nope"), 404, "NOT_FOUND");
  ExpectError(client_->Get("/api/motions/nope/frames"), 404, "NOT_FOUND");
  ExpectError(client_->Get("/api/motions/nope/recording"), 404, "NOT_FOUND");
  ExpectError(client_->Get("/api/motions/walk/frames?segment=x"), 400, "INVALID_ARGUMENT");
  ExpectError(client_->Get("/api/motions/walk/frames?segment=99"), 400, "INVALID_ARGUMENT");
  ExpectError(client_->Get("/api/motions?page_size=5000"), 400, "INVALID_ARGUMENT");
  ExpectError(client_->Get("/api/motions?page_token=garbage"), 400, "INVALID_ARGUMENT");
}

TEST_F(HttpGatewayTest, OversizeBodiesAre413) {
  Start("", 4096);
  const std::string body = R"({"motion": "walk", "label": ")" + std::string(8192, 'x') + "\"}";
  ExpectError(client_->Post("/api/query", body, "application/json"), 413, "RESOURCE_EXHAUSTED");
  auto res = client_->Post("/api/query", R"({"motion": "walk"})", "application/json");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200);
}

TEST_F(HttpGatewayTest, AnswersAreTheGrpcAnswers) {
  Start();
  const std::string weights = R"({"head": 0, "trunk": 0.5, "left_leg": 2})";
  auto res = client_->Post("/api/query", R"({"motion": "walk", "k": 5, "weights": )" +
                                             weights + "}",
                           "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json hits = json::parse(res->body)["hits"];
  v1::QueryRequest request;
  request.set_motion("walk");
  request.set_k(5);
  (*request.mutable_weights())["head"] = 0;
  (*request.mutable_weights())["trunk"] = 0.5;
  (*request.mutable_weights())["left_leg"] = 2;
  v1::QueryReply reply;
  grpc::ClientContext ctx;
  ASSERT_TRUE(stub_->Query(&ctx, request, &reply).ok());
  ASSERT_EQ(hits.size(), static_cast<size_t>(reply.hits_size()));
  ASSERT_GT(hits.size(), 0u);
  for (int i = 0; i < reply.hits_size(); ++i) {
    EXPECT_EQ(hits[i]["motion"], reply.hits(i).motion());
    EXPECT_EQ(hits[i]["start"], reply.hits(i).start());
    EXPECT_EQ(hits[i]["end"], reply.hits(i).end());
    EXPECT_DOUBLE_EQ(hits[i]["distance"].get<double>(), reply.hits(i).distance());
    EXPECT_EQ(hits[i]["part_distances"].size(), 6u);
    EXPECT_EQ(hits[i]["mirrored"], false);
  }
  // mirror and tempo_invariant pass through as the proto's fields.
  res = client_->Post("/api/query",
                      R"({"motion": "walk", "k": 5, "mirror": true, "tempo_invariant": true})",
                      "application/json");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json variant_hits = json::parse(res->body)["hits"];
  request.clear_weights();
  request.set_mirror(true);
  request.set_tempo_invariant(true);
  v1::QueryReply variant_reply;
  grpc::ClientContext variant_ctx;
  ASSERT_TRUE(stub_->Query(&variant_ctx, request, &variant_reply).ok());
  ASSERT_EQ(variant_hits.size(), static_cast<size_t>(variant_reply.hits_size()));
  for (int i = 0; i < variant_reply.hits_size(); ++i) {
    EXPECT_EQ(variant_hits[i]["motion"], variant_reply.hits(i).motion());
    EXPECT_EQ(variant_hits[i]["mirrored"], variant_reply.hits(i).mirrored());
    EXPECT_DOUBLE_EQ(variant_hits[i]["distance"].get<double>(), variant_reply.hits(i).distance());
  }

  res = client_->Get("/api/motions?page_size=2");
  ASSERT_TRUE(res);
  json page = json::parse(res->body);
  ASSERT_EQ(page["motions"].size(), 2u);
  EXPECT_EQ(page["motions"][0]["name"], "run");
  res = client_->Get("/api/motions?page_size=2&page_token=" +
                     page["next_page_token"].get<std::string>());
  ASSERT_TRUE(res);
  page = json::parse(res->body);
  ASSERT_EQ(page["motions"].size(), 1u);
  EXPECT_EQ(page["motions"][0]["name"], "wave");
  EXPECT_EQ(page["next_page_token"], "");

  res = client_->Get("/api/motions/walk");
  ASSERT_TRUE(res);
  const json info = json::parse(res->body);
  EXPECT_EQ(info["frames"], 180);
  EXPECT_EQ(info["body_parts"].size(), 6u);
  // The BVH's hierarchy, as the reader gave it: the root first.
  const Motion walk = testing_util::SynthMotion("walk", 3.0, 7, "walk");
  ASSERT_FALSE(walk.point_parents.empty());
  EXPECT_EQ(info["point_parents"], json(walk.point_parents));
  EXPECT_EQ(info["point_parents"][0], -1);
  for (const char* what : {"frames", "recording"}) {
    SCOPED_TRACE(what);
    res = client_->Get(std::string("/api/motions/walk/") + what);
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    const json take = json::parse(res->body);
    EXPECT_EQ(take["frames"], 180);
    EXPECT_EQ(take["point_names"], info["point_names"]);
    EXPECT_EQ(take["positions"].size(), 180 * 3 * info["point_names"].size());
  }
}

// A stored name holding '/' (ingest --names path) is reached as %2F; the
// routes below it are told apart on the raw path, so 'walk/frames' is a
// name and sub/dir/walk is not.
TEST_F(HttpGatewayTest, NamesWithSlashesAreReachedEncoded) {
  Start();
  Motion nested = testing_util::SynthMotion("walk", 3.0, 9, "walk");
  nested.name = "sub/dir/walk";
  IngestResult result;
  const Status st = store_->Ingest(nested, "nested-hash", IngestOptions(), &result);
  ASSERT_TRUE(st.ok()) << st.ToString();
  auto res = client_->Get("/api/motions/sub%2Fdir%2Fwalk");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(json::parse(res->body)["name"], "sub/dir/walk");
  for (const char* what : {"frames", "recording"}) {
    SCOPED_TRACE(what);
    res = client_->Get(std::string("/api/motions/sub%2fdir%2Fwalk/") + what);
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    EXPECT_EQ(json::parse(res->body)["frames"], 180);
  }
  res = client_->Get("/api/motions/sub%2Fdir%2Fwalk/extend?seconds=0.5");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  res = client_->Get("/api/motions/sub%2Fdir%2Fwalk/generate?seconds=1");
  ASSERT_TRUE(res);
  EXPECT_EQ(res->status, 200) << res->body;
  ExpectError(client_->Get("/api/motions/sub/dir/walk"), 404, "NOT_FOUND");
  ExpectError(client_->Get("/api/motions/walk%2Fframes"), 404, "NOT_FOUND");
  ExpectError(client_->Get("/api/motions/walk/nothing"), 404, "NOT_FOUND");
  ExpectError(client_->Get("/api/motions/walk/frames/more"), 404, "NOT_FOUND");
}

// GET /api/motions rows hold the values GET /api/motions/NAME has, key by
// key, the stored format, hash and network among them.
TEST_F(HttpGatewayTest, ListRowsCarryTheMotionsValues) {
  Start();
  auto res = client_->Get("/api/motions");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  const json rows = json::parse(res->body)["motions"];
  ASSERT_EQ(rows.size(), 3u) << res->body;
  for (const json& row : rows) {
    const std::string name = row["name"].get<std::string>();
    SCOPED_TRACE(name);
    res = client_->Get("/api/motions/" + name);
    ASSERT_TRUE(res);
    ASSERT_EQ(res->status, 200) << res->body;
    const json info = json::parse(res->body);
    for (const auto& [key, value] : row.items()) {
      ASSERT_TRUE(info.contains(key)) << key;
      EXPECT_EQ(value, info[key]) << key;
    }
    EXPECT_EQ(row.value("source_format", ""), "bvh") << row;
    EXPECT_EQ(row.value("content_hash", ""), name + "-hash") << row;
    EXPECT_EQ(row.value("basis", ""), "torus") << row;
    EXPECT_EQ(row.value("centers", ""), "harmonic") << row;
    EXPECT_EQ(row.value("oscillators", 0), 2) << row;
    EXPECT_EQ(row.value("satellites", 0), 100) << row;
  }
}

// Extend and Generate are the RPCs' answers too: frames continued past the
// recording, a retimed sequence with what was played, and gRPC's errors.
TEST_F(HttpGatewayTest, ExtendAndGenerateRoutes) {
  Start();
  auto res = client_->Get("/api/motions/walk/extend?seconds=1");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  json take = json::parse(res->body);
  EXPECT_EQ(take["frames"], 180 + 60);
  res = client_->Get("/api/motions/walk/extend?seconds=0.5&from_frame=100");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  EXPECT_EQ(json::parse(res->body)["frames"], 100 + 30);
  res = client_->Get("/api/motions/walk/generate?tempo=2&seconds=2&then=run&transition=0.5");
  ASSERT_TRUE(res);
  ASSERT_EQ(res->status, 200) << res->body;
  take = json::parse(res->body);
  EXPECT_EQ(take["frames"], 120);
  ASSERT_EQ(take["generated"].size(), 2u);
  EXPECT_EQ(take["generated"][0]["motion"], "walk");
  EXPECT_EQ(take["generated"][1]["motion"], "run");
  const double played = take["generated"][0]["frequencies_hz"][0];
  const double stored = take["generated"][0]["stored_frequencies_hz"][0];
  EXPECT_DOUBLE_EQ(played, 2 * stored);

  ExpectError(client_->Get("/api/motions/nope/extend?seconds=1"), 404, "NOT_FOUND");
  ExpectError(client_->Get("/api/motions/walk/extend?seconds=-1"), 400, "INVALID_ARGUMENT");
  ExpectError(client_->Get("/api/motions/walk/extend"), 400, "INVALID_ARGUMENT");
  ExpectError(client_->Get("/api/motions/walk/generate?tempo=5"), 400, "INVALID_ARGUMENT");
  ExpectError(client_->Get("/api/motions/walk/generate?then=nope"), 404, "NOT_FOUND");
  ExpectError(client_->Get("/api/motions/walk/generate?segment=9"), 404, "NOT_FOUND");
}

TEST_F(HttpGatewayTest, ALoopbackListenerAnswersOnlyLoopbackNames) {
  Start();
  for (const char* host : {"localhost", "localhost:8080", "127.0.0.1:1", "[::1]:80"}) {
    auto res = client_->Get("/api/motions", {{"Host", host}});
    ASSERT_TRUE(res);
    EXPECT_EQ(res->status, 200) << host;
  }
  for (const char* host : {"evil.example", "evil.example:8080", "127.0.0.1.evil.example"}) {
    SCOPED_TRACE(host);
    ExpectError(client_->Get("/api/motions", {{"Host", host}}), 403, "PERMISSION_DENIED");
    ExpectError(client_->Get("/", {{"Host", host}}), 403, "PERMISSION_DENIED");
  }
}

TEST_F(HttpGatewayTest, ABusyPortIsAnError) {
  Start();
  HttpGateway second(server_.get(), store_.get(), HttpOptions());
  int bound = 0;
  EXPECT_FALSE(second.Start("127.0.0.1", port_, &bound).ok());
}

// Clients on threads of their own: every answer equals the one-at-a-time
// answer, and Stop, called from two threads while requests are in flight,
// returns in both and leaves no request hanging.
TEST_F(HttpGatewayTest, ConcurrentClientsAndStop) {
  Start();
  const std::string query = R"({"motion": "walk", "k": 2})";
  const auto list = client_->Get("/api/motions");
  const auto get = client_->Get("/api/motions/run");
  const auto hits = client_->Post("/api/query", query, "application/json");
  ASSERT_TRUE(list && get && hits);
  ASSERT_EQ(hits->status, 200) << hits->body;
  constexpr int kClients = 4;
  std::vector<int> wrong(kClients, 0);
  std::vector<std::thread> clients;
  for (int c = 0; c < kClients; ++c) {
    clients.emplace_back([&, c] {
      httplib::Client client("127.0.0.1", port_);
      WaitAsLongAsASanitizerNeeds(&client);
      for (int i = 0; i < 6; ++i) {
        const auto a = client.Get("/api/motions");
        const auto b = client.Get("/api/motions/run");
        const auto q = client.Post("/api/query", query, "application/json");
        if (!a || a->body != list->body) ++wrong[c];
        if (!b || b->body != get->body) ++wrong[c];
        if (!q || q->body != hits->body) ++wrong[c];
      }
    });
  }
  for (std::thread& t : clients) t.join();
  for (int c = 0; c < kClients; ++c) EXPECT_EQ(wrong[c], 0) << "client " << c;

  std::atomic<bool> stopped{false};
  std::vector<std::thread> late;
  for (int c = 0; c < 2; ++c) {
    late.emplace_back([&] {
      httplib::Client client("127.0.0.1", port_);
      client.set_connection_timeout(std::chrono::seconds(2));
      client.set_read_timeout(std::chrono::seconds(5));
      while (!stopped.load()) client.Post("/api/query", query, "application/json");
    });
  }
  std::this_thread::sleep_for(std::chrono::milliseconds(50));
  std::thread second_stopper([&] { http_->Stop(); });
  http_->Stop();
  second_stopper.join();
  stopped = true;
  for (std::thread& t : late) t.join();
  EXPECT_FALSE(httplib::Client("127.0.0.1", port_).Get("/api/motions"));
}

TEST(HttpAddressTest, ParsesHostPortAndPortAlone) {
  std::string host;
  int port = 0;
  ASSERT_TRUE(ParseHttpAddress("8080", &host, &port));
  EXPECT_EQ(host, "127.0.0.1");
  EXPECT_EQ(port, 8080);
  ASSERT_TRUE(ParseHttpAddress("0.0.0.0:0", &host, &port));
  EXPECT_EQ(host, "0.0.0.0");
  EXPECT_EQ(port, 0);
  ASSERT_TRUE(ParseHttpAddress("[::1]:9", &host, &port));
  EXPECT_EQ(host, "::1");
  for (const char* bad : {"", ":80", "host:", "host:x", "host:70000", "123456"}) {
    EXPECT_FALSE(ParseHttpAddress(bad, &host, &port)) << bad;
  }
}

}  // namespace
}  // namespace motiondb
