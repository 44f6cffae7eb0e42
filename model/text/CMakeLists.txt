# model/text/: the torch-free text front end (tokenizer, POS tagger, lemmatizer on WordNet,
# word vectors, word vectorizer). Only the C++ standard library and skeleton/.
add_library(t2m_text STATIC
  wordnet_lexicon.cpp
  word_splitter.cpp
  pos_tagger.cpp
  caption_tokenizer.cpp
  word_vectors.cpp
  word_vectorizer.cpp
  token_report.cpp
  prompt_file.cpp
  wordnet_relations.cpp
  retrofit.cpp
)
target_include_directories(t2m_text PUBLIC ${PROJECT_SOURCE_DIR})
target_link_libraries(t2m_text PUBLIC skeleton)

# t2m_tokenize: captions on stdin -> HumanML3D tokens on stdout (used by tools/train_word_vectors.sh).
add_executable(t2m_tokenize tokenize_main.cpp)
target_link_libraries(t2m_tokenize PRIVATE t2m_text)

# t2m_retrofit: word vectors retrofitted to WordNet, caption words anchored (tools/train_word_vectors.sh).
add_executable(t2m_retrofit retrofit_main.cpp)
target_link_libraries(t2m_retrofit PRIVATE t2m_text)
